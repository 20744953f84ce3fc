// The remote cache: SHA-256, URLs, the hand-encoded ActionResult, and the
// client against an in-process HTTP server that stores, fails or lies.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <httplib.h>

#include "baker/cache/local_cache.h"
#include "baker/cache/remote_cache.h"
#include "baker/cache/sha256.h"
#include "support/loopback.h"
#include "support/temp_dir.h"

namespace {

using kiln::Hash128;
using kiln::RemoteCache;
using kiln::RemoteDigest;
using kiln::RemoteOptions;
using kiln::RemoteUrl;

std::vector<uint8_t> bytes_of(std::string_view s) {
  return {s.begin(), s.end()};
}

// ---- SHA-256

TEST(RemoteSha256, MatchesTheFips180Vectors) {
  EXPECT_EQ(kiln::sha256_hex(bytes_of("")),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(kiln::sha256_hex(bytes_of("abc")),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(kiln::sha256_hex(bytes_of("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq")),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(kiln::sha256_hex(std::vector<uint8_t>(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// ---- URLs

RemoteUrl parse_ok(std::string_view text) {
  std::string why;
  std::optional<RemoteUrl> url = kiln::parse_remote_url(text, why);
  EXPECT_TRUE(url) << text << ": " << why;
  return url.value_or(RemoteUrl{});
}

std::string parse_error(std::string_view text) {
  std::string why;
  EXPECT_FALSE(kiln::parse_remote_url(text, why)) << text;
  return why;
}

TEST(RemoteUrl, ParsesHostPortAndPrefix) {
  RemoteUrl u = parse_ok("http://cache.example:9090/some/prefix");
  EXPECT_EQ(u.host, "cache.example");
  EXPECT_EQ(u.port, 9090);
  EXPECT_EQ(u.prefix, "/some/prefix");
  EXPECT_EQ(u.text(), "http://cache.example:9090/some/prefix");
}

TEST(RemoteUrl, DefaultsToPort80AndDropsTrailingSlashes) {
  RemoteUrl u = parse_ok("HTTP://10.0.0.7//");
  EXPECT_EQ(u.host, "10.0.0.7");
  EXPECT_EQ(u.port, 80);
  EXPECT_EQ(u.prefix, "");
  EXPECT_EQ(parse_ok("http://h:8080/a/b/").prefix, "/a/b");
}

TEST(RemoteUrl, AcceptsBracketedIpv6Addresses) {
  RemoteUrl u = parse_ok("http://[::1]:8080/c");
  EXPECT_EQ(u.host, "::1");
  EXPECT_EQ(u.port, 8080);
  EXPECT_EQ(u.text(), "http://[::1]:8080/c");
}

TEST(RemoteUrl, RejectsWhatTheClientCannotSpeakNamingTheProblem) {
  EXPECT_NE(parse_error("https://cache:443").find("https"), std::string::npos);
  EXPECT_NE(parse_error("grpc://cache:9092").find("http://"), std::string::npos);
  EXPECT_NE(parse_error("cache:8080").find("http://"), std::string::npos);
  EXPECT_NE(parse_error("http://user:pw@cache/").find("credentials"), std::string::npos);
  EXPECT_NE(parse_error("http://cache/?x=1").find("query"), std::string::npos);
  EXPECT_NE(parse_error("http:///prefix").find("no host"), std::string::npos);
  EXPECT_NE(parse_error("http://ca che/").find("host"), std::string::npos);
  for (const char* port : {"0", "65536", "80a", "", "123456"})
    EXPECT_NE(parse_error(std::string("http://cache:") + port).find("port"), std::string::npos)
        << port;
  EXPECT_NE(parse_error("http://cache/a b").find("path"), std::string::npos);
  EXPECT_NE(parse_error("http://[::1/").find("IPv6"), std::string::npos);
}

// ---- entries

const RemoteDigest kDigest{"ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad", 3};

std::optional<RemoteDigest> decode(std::span<const uint8_t> b, std::string_view path,
                                   std::string& why) {
  return kiln::decode_action_result(b, path, kiln::kDefaultCacheMaxBytes, why);
}

TEST(RemoteActionResult, RoundTripsTheDigestOfItsOutputFile) {
  std::vector<uint8_t> b = kiln::encode_action_result("kiln/value", {kDigest.hash, 1234567});
  std::string why;
  std::optional<RemoteDigest> d = decode(b, "kiln/value", why);
  ASSERT_TRUE(d) << why;
  EXPECT_EQ(d->hash, kDigest.hash);
  EXPECT_EQ(d->size, 1234567u);
}

TEST(RemoteActionResult, IsTheRemoteExecutionApiWireFormat) {
  // ActionResult{output_files: [OutputFile{path: "p", digest: Digest{hash, size_bytes: 3}}]},
  // as protoc encodes it.
  std::vector<uint8_t> want = {0x12, 0x49, 0x0a, 0x01, 'p', 0x12, 0x44, 0x0a, 0x40};
  want.insert(want.end(), kDigest.hash.begin(), kDigest.hash.end());
  want.insert(want.end(), {0x10, 0x03});
  EXPECT_EQ(kiln::encode_action_result("p", kDigest), want);
}

TEST(RemoteActionResult, FindsItsFileAmongFieldsOtherToolsWrite) {
  // exit_code 0 (varint), another output file, stdout_raw, then kiln's, then
  // a fixed64 and a fixed32 field: all but kiln's file are skipped.
  std::vector<uint8_t> b = {0x20, 0x00};
  std::vector<uint8_t> other = kiln::encode_action_result("bazel-out/x", {std::string(64, 'f'), 9});
  b.insert(b.end(), other.begin(), other.end());
  b.insert(b.end(), {0x2a, 0x02, 'h', 'i'});
  std::vector<uint8_t> ours = kiln::encode_action_result("kiln/output", kDigest);
  b.insert(b.end(), ours.begin(), ours.end());
  b.insert(b.end(), {0x69, 1, 2, 3, 4, 5, 6, 7, 8, 0x75, 1, 2, 3, 4});
  std::string why;
  std::optional<RemoteDigest> d = decode(b, "kiln/output", why);
  ASSERT_TRUE(d) << why;
  EXPECT_EQ(d->hash, kDigest.hash);
  EXPECT_EQ(d->size, 3u);
}

TEST(RemoteActionResult, EveryTruncationIsRejected) {
  std::vector<uint8_t> b = kiln::encode_action_result("kiln/value", kDigest);
  for (size_t n = 0; n < b.size(); ++n) {
    std::string why;
    EXPECT_FALSE(decode(std::span(b).first(n), "kiln/value", why)) << n;
    EXPECT_FALSE(why.empty()) << n;
  }
}

TEST(RemoteActionResult, GarbageIsRejectedWithAReason) {
  std::string why;
  EXPECT_FALSE(decode(bytes_of("<html><body>Not Found</body></html>"), "kiln/value", why));
  EXPECT_FALSE(why.empty());
  // A varint of eleven continuation bytes.
  EXPECT_FALSE(decode(std::vector<uint8_t>(11, 0xff), "kiln/value", why));
  // A length beyond the end.
  EXPECT_FALSE(decode(std::vector<uint8_t>{0x12, 0x7f, 0x0a}, "kiln/value", why));
  // Field number 0, a group (wire type 3), output_files as a varint.
  EXPECT_FALSE(decode(std::vector<uint8_t>{0x02, 0x00}, "kiln/value", why));
  EXPECT_FALSE(decode(std::vector<uint8_t>{0x13}, "kiln/value", why));
  EXPECT_FALSE(decode(std::vector<uint8_t>{0x10, 0x01}, "kiln/value", why));
}

TEST(RemoteActionResult, AnotherKindsFileIsNotThisKinds) {
  std::vector<uint8_t> b = kiln::encode_action_result("kiln/output", kDigest);
  std::string why;
  EXPECT_FALSE(decode(b, "kiln/value", why));
  EXPECT_NE(why.find("kiln/value"), std::string::npos) << why;
}

TEST(RemoteActionResult, DigestsMustBeHexAndOfAPlausibleSize) {
  std::string why;
  for (std::string hash : {std::string(63, 'a'), std::string(64, 'A'), std::string(64, 'g')}) {
    std::vector<uint8_t> b = kiln::encode_action_result("k", {hash, 1});
    EXPECT_FALSE(decode(b, "k", why)) << hash;
  }
  // size_bytes -1, as an int64 varint.
  std::vector<uint8_t> negative = kiln::encode_action_result("k", {kDigest.hash, ~uint64_t(0)});
  EXPECT_FALSE(decode(negative, "k", why));
  std::vector<uint8_t> big = kiln::encode_action_result("k", {kDigest.hash, 1001});
  EXPECT_FALSE(kiln::decode_action_result(big, "k", 1000, why));
  EXPECT_TRUE(kiln::decode_action_result(big, "k", 1001, why)) << why;
}

TEST(RemoteActionKey, IsFixedAndSeparatesKindsAndKeys) {
  // Shared caches outlive kiln versions: the scheme must not change by accident.
  EXPECT_EQ(kiln::remote_action_key("value", Hash128{1, 2}),
            kiln::sha256_hex(bytes_of(std::string("kiln remote cache entry v1\0value\0", 33) +
                                      std::string("\0\0\0\0\0\0\0\1\0\0\0\0\0\0\0\2", 16))));
  EXPECT_NE(kiln::remote_action_key("value", Hash128{1, 2}),
            kiln::remote_action_key("output", Hash128{1, 2}));
  EXPECT_NE(kiln::remote_action_key("value", Hash128{1, 2}),
            kiln::remote_action_key("value", Hash128{2, 1}));
}

// ---- the client against a server

// An HTTP cache in memory: GET, HEAD and PUT of any path. `fault`, when set,
// answers a request instead when it returns true.
class FakeServer {
 public:
  using Fault = std::function<bool(const httplib::Request&, httplib::Response&)>;

  explicit FakeServer(Fault fault = {}) : fault_(std::move(fault)) {
    server_.Get(".*", [this](const httplib::Request& req, httplib::Response& res) {
      ++requests;
      if (fault_ && fault_(req, res)) return;
      std::lock_guard lock(mutex_);
      auto it = files_.find(req.path);
      if (it == files_.end()) {
        res.status = 404;
        res.set_content("<html>404</html>", "text/html");
        return;
      }
      res.set_content(it->second, "application/octet-stream");
    });
    server_.Put(".*", [this](const httplib::Request& req, httplib::Response& res) {
      ++requests;
      ++puts;
      if (fault_ && fault_(req, res)) return;
      std::lock_guard lock(mutex_);
      files_[req.path] = req.body;
      res.status = 201;
    });
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
  }
  ~FakeServer() {
    server_.stop();
    thread_.join();
  }

  std::string url(const std::string& prefix = "/c") const {
    return "http://127.0.0.1:" + std::to_string(port_) + prefix;
  }
  std::map<std::string, std::string> files() {
    std::lock_guard lock(mutex_);
    return files_;
  }
  void set_file(const std::string& path, std::string body) {
    std::lock_guard lock(mutex_);
    files_[path] = std::move(body);
  }

  std::atomic<int> requests{0};
  std::atomic<int> puts{0};

 private:
  Fault fault_;
  httplib::Server server_;
  int port_ = 0;
  std::thread thread_;
  std::mutex mutex_;
  std::map<std::string, std::string> files_;
};

struct Warnings {
  std::mutex m;
  std::vector<std::string> lines;
  RemoteCache::WarningFn fn() {
    return [this](const std::string& s) {
      std::lock_guard lock(m);
      lines.push_back(s);
    };
  }
  bool any_contains(const std::string& s) {
    std::lock_guard lock(m);
    for (const std::string& l : lines)
      if (l.find(s) != std::string::npos) return true;
    return false;
  }
  size_t size() {
    std::lock_guard lock(m);
    return lines.size();
  }
};

RemoteUrl url_of(const std::string& text) {
  std::string why;
  return kiln::parse_remote_url(text, why).value();
}

// Short timeouts and no pauses, so that fault tests finish quickly.
RemoteOptions quick(bool read_only = false) {
  RemoteOptions o;
  o.read_only = read_only;
  o.connect_timeout = std::chrono::milliseconds(500);
  o.io_timeout = std::chrono::milliseconds(300);
  o.backoff = std::chrono::milliseconds(1);
  return o;
}

const Hash128 kKey{0x1234, 0x5678};
const std::vector<uint8_t> kBlob = bytes_of("a cached result, a few bytes long");

TEST(RemoteCache, PutStoresBlobAndEntryUnderThePrefixAndGetReadsThemBack) {
  FakeServer server;
  Warnings w;
  RemoteCache writer(url_of(server.url("/some/prefix/")), quick(), w.fn());
  ASSERT_TRUE(writer.put("value", kKey, kBlob));
  const std::string sha = kiln::sha256_hex(kBlob);
  const std::string ac = "/some/prefix/ac/" + kiln::remote_action_key("value", kKey);
  std::map<std::string, std::string> files = server.files();
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files["/some/prefix/cas/" + sha], std::string(kBlob.begin(), kBlob.end()));
  std::string why;
  std::optional<RemoteDigest> d = decode(bytes_of(files[ac]), "kiln/value", why);
  ASSERT_TRUE(d) << why;
  EXPECT_EQ(d->hash, sha);
  EXPECT_EQ(d->size, kBlob.size());

  RemoteCache reader(url_of(server.url("/some/prefix")), quick(), w.fn());
  EXPECT_EQ(reader.get("value", kKey), kBlob);
  EXPECT_FALSE(reader.get("output", kKey)) << "kinds are separate entries";
  EXPECT_EQ(w.size(), 0u);
}

TEST(RemoteCache, ABlobTheServerHoldsIsNotUploadedAgain) {
  FakeServer server;
  RemoteCache cache(url_of(server.url()), quick());
  ASSERT_TRUE(cache.put("value", kKey, kBlob));
  ASSERT_EQ(server.puts, 2);
  ASSERT_TRUE(cache.put("output", kKey, kBlob));
  EXPECT_EQ(server.puts, 3) << "only the second /ac/ entry";
}

TEST(RemoteCache, ReadOnlyReadsButNeverPuts) {
  FakeServer server;
  RemoteCache(url_of(server.url()), quick()).put("value", kKey, kBlob);
  const int puts = server.puts;
  RemoteCache cache(url_of(server.url()), quick(/*read_only=*/true));
  EXPECT_FALSE(cache.put("value", Hash128{9, 9}, kBlob));
  EXPECT_EQ(cache.get("value", kKey), kBlob);
  EXPECT_EQ(server.puts, puts);
}

TEST(RemoteCache, AMissIsQuiet) {
  FakeServer server;
  Warnings w;
  RemoteCache cache(url_of(server.url()), quick(), w.fn());
  EXPECT_FALSE(cache.get("value", kKey));
  EXPECT_EQ(w.size(), 0u);
  EXPECT_TRUE(cache.enabled());
}

TEST(RemoteCache, ABlobThatDoesNotMatchItsDigestIsNeverReturned) {
  FakeServer server;
  RemoteCache(url_of(server.url()), quick()).put("value", kKey, kBlob);
  const std::string cas = "/c/cas/" + kiln::sha256_hex(kBlob);
  std::string wrong(kBlob.begin(), kBlob.end());
  wrong[3] ^= 1;
  for (const std::string& body : {wrong, wrong.substr(0, 10), wrong + "x", std::string()}) {
    server.set_file(cas, body);
    Warnings w;
    RemoteCache cache(url_of(server.url()), quick(), w.fn());
    EXPECT_FALSE(cache.get("value", kKey)) << body;
    EXPECT_TRUE(w.any_contains(cas)) << body;
  }
}

TEST(RemoteCache, HtmlForAnEntryIsAMissAndAWarning) {
  FakeServer server([](const httplib::Request&, httplib::Response& res) {
    res.set_content("<!doctype html><html><body>Welcome!</body></html>", "text/html");
    return true;
  });
  Warnings w;
  RemoteCache cache(url_of(server.url()), quick(), w.fn());
  EXPECT_FALSE(cache.get("value", kKey));
  EXPECT_TRUE(w.any_contains("not an entry kiln reads"));
}

TEST(RemoteCache, ServerErrorsAreRetriedThenSwitchTheRemoteOff) {
  FakeServer server([](const httplib::Request&, httplib::Response& res) {
    res.status = 500;
    return true;
  });
  Warnings w;
  RemoteCache cache(url_of(server.url()), quick(), w.fn());
  EXPECT_FALSE(cache.get("value", kKey));
  EXPECT_EQ(server.requests, 3) << "one request and two retries";
  EXPECT_FALSE(cache.enabled());
  EXPECT_TRUE(w.any_contains("HTTP 500"));
  EXPECT_TRUE(w.any_contains("switched off"));
  EXPECT_EQ(w.size(), 2u) << "one warning for the request, one for switching off";
  EXPECT_FALSE(cache.get("value", kKey));
  EXPECT_FALSE(cache.put("value", kKey, kBlob));
  EXPECT_EQ(server.requests, 3) << "nothing asked once switched off";
}

TEST(RemoteCache, NothingListeningSwitchesTheRemoteOffWithAWarning) {
  Warnings w;
  const kiln::test::ReservedPort refusing;
  RemoteCache cache(url_of("http://127.0.0.1:" + std::to_string(refusing.port())), quick(), w.fn());
  EXPECT_FALSE(cache.put("value", kKey, kBlob));
  EXPECT_FALSE(cache.enabled());
  EXPECT_TRUE(w.any_contains("could not connect"));
  EXPECT_TRUE(w.any_contains("switched off"));
  EXPECT_FALSE(cache.get("value", kKey));
}

TEST(RemoteCache, ASlowServerTimesOutIntoAMiss) {
  FakeServer server([](const httplib::Request&, httplib::Response& res) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1200));
    res.status = 404;
    return true;
  });
  Warnings w;
  RemoteOptions o = quick();
  o.retries = 0;
  RemoteCache cache(url_of(server.url()), o, w.fn());
  EXPECT_FALSE(cache.get("value", kKey));
  EXPECT_TRUE(w.any_contains("timed out"));
}

TEST(RemoteCache, ATruncatedBodyIsAMiss) {
  FakeServer server;
  RemoteCache(url_of(server.url()), quick()).put("value", kKey, kBlob);
  const std::string cas = "/c/cas/" + kiln::sha256_hex(kBlob);
  FakeServer liar([&](const httplib::Request& req, httplib::Response& res) {
    if (req.path != cas) return false;
    // Promises the whole blob, sends half of it, then drops the connection.
    res.set_content_provider(kBlob.size(), "application/octet-stream",
                             [](size_t offset, size_t, httplib::DataSink& sink) {
                               if (offset > 0) return false;
                               sink.write(reinterpret_cast<const char*>(kBlob.data()),
                                          kBlob.size() / 2);
                               return true;
                             });
    return true;
  });
  for (const auto& [path, body] : server.files()) liar.set_file(path, body);
  Warnings w;
  RemoteCache cache(url_of(liar.url()), quick(), w.fn());
  EXPECT_FALSE(cache.get("value", kKey));
  EXPECT_TRUE(w.any_contains(cas));
}

TEST(RemoteCache, AnEntryClaimingAHugeBlobIsNotDownloaded) {
  FakeServer server;
  RemoteOptions o = quick();
  o.max_blob_bytes = 8;
  RemoteCache(url_of(server.url()), quick()).put("value", kKey, kBlob);
  Warnings w;
  RemoteCache cache(url_of(server.url()), o, w.fn());
  const int before = server.requests;
  EXPECT_FALSE(cache.get("value", kKey));
  EXPECT_EQ(server.requests, before + 1) << "the entry, not the blob";
  EXPECT_TRUE(w.any_contains("bytes allowed"));
}

// ---- local in front of remote

TEST(TieredCache, ARemoteHitIsKeptLocally) {
  kiln::test::TempDir tmp;
  auto server = std::make_unique<FakeServer>();
  RemoteCache(url_of(server->url()), quick()).put("value", kKey, kBlob);
  kiln::LocalCache local(tmp.path());
  RemoteCache remote(url_of(server->url()), quick());
  kiln::TieredCache tiered(local, remote);
  EXPECT_EQ(tiered.get("value", kKey), kBlob);
  EXPECT_EQ(local.get("value", kKey), kBlob);
  const int requests = server->requests;
  EXPECT_EQ(tiered.get("value", kKey), kBlob);
  EXPECT_EQ(server->requests, requests) << "served locally";
}

TEST(TieredCache, PutsGoToBothAndManifestsStayLocal) {
  kiln::test::TempDir tmp;
  FakeServer server;
  kiln::LocalCache local(tmp.path());
  RemoteCache remote(url_of(server.url()), quick());
  kiln::TieredCache tiered(local, remote);
  EXPECT_TRUE(tiered.put("output", kKey, kBlob));
  EXPECT_EQ(local.get("output", kKey), kBlob);
  EXPECT_EQ(RemoteCache(url_of(server.url()), quick()).get("output", kKey), kBlob);

  const int requests = server.requests;
  EXPECT_TRUE(tiered.put("manifest", kKey, kBlob));
  EXPECT_FALSE(tiered.get("manifest", Hash128{7, 7}));
  EXPECT_EQ(server.requests, requests);
  EXPECT_EQ(tiered.entry_path("value", kKey), local.entry_path("value", kKey));
}

TEST(TieredCache, ARemoteThatIsDownLeavesTheLocalCacheWorking) {
  kiln::test::TempDir tmp;
  kiln::LocalCache local(tmp.path());
  Warnings w;
  const kiln::test::ReservedPort refusing;
  RemoteCache remote(url_of("http://127.0.0.1:" + std::to_string(refusing.port())), quick(),
                     w.fn());
  kiln::TieredCache tiered(local, remote);
  EXPECT_FALSE(tiered.get("value", kKey));
  EXPECT_TRUE(tiered.put("value", kKey, kBlob));
  EXPECT_EQ(tiered.get("value", kKey), kBlob);
  EXPECT_TRUE(w.any_contains("switched off"));
}

}  // namespace
