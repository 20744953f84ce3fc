#include "baker/cache/remote_cache.h"

#include <algorithm>
#include <cctype>
#include <exception>
#include <thread>

#include <fmt/format.h>
#include <httplib.h>

#include "baker/cache/sha256.h"

namespace kiln {

namespace {

// Larger than any ActionResult kiln writes (about 90 bytes), small enough
// that a server answering with a web page costs nothing.
constexpr uint64_t kMaxActionResultBytes = 64 * 1024;

bool is_lower_hex(std::string_view s) {
  return std::all_of(s.begin(), s.end(),
                     [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

bool is_host_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.' || c == '_';
}

// RFC 3986 path characters (unreserved, sub-delims, ':', '@', '%'), and '/'.
bool is_path_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) ||
         std::string_view("-._~!$&'()*+,;=:@%/").find(c) != std::string_view::npos;
}

// What went wrong with a request that got no reply, for people.
std::string describe(httplib::Error e) {
  switch (e) {
    case httplib::Error::Connection:
      return "could not connect";
    case httplib::Error::ConnectionTimeout:
      return "connecting timed out";
    case httplib::Error::Read:
      return "reading the reply failed or timed out";
    case httplib::Error::Write:
      return "sending the request failed or timed out";
    default:
      return "request failed (" + httplib::to_string(e) + ")";
  }
}

// --- Protocol Buffers wire format, as much of it as an ActionResult needs.
//
// The /ac/ entry is a Remote Execution API ActionResult because bazel-remote
// checks that AC entries are one (and that the blobs they name exist). kiln
// needs one OutputFile with a Digest: a dozen bytes of wire format, encoded
// and decoded by hand here rather than through a protobuf dependency and the
// REAPI .proto files.
//   ActionResult { repeated OutputFile output_files = 2; ... }
//   OutputFile   { string path = 1; Digest digest = 2; ... }
//   Digest       { string hash = 1; int64 size_bytes = 2; }

constexpr int kVarint = 0, kFixed64 = 1, kLengthDelimited = 2, kFixed32 = 5;

void put_varint(std::vector<uint8_t>& out, uint64_t v) {
  while (v >= 0x80) {
    out.push_back(uint8_t(v | 0x80));
    v >>= 7;
  }
  out.push_back(uint8_t(v));
}

void put_bytes_field(std::vector<uint8_t>& out, int field, std::span<const uint8_t> bytes) {
  put_varint(out, uint64_t(field) << 3 | kLengthDelimited);
  put_varint(out, bytes.size());
  out.insert(out.end(), bytes.begin(), bytes.end());
}

void put_string_field(std::vector<uint8_t>& out, int field, std::string_view s) {
  put_bytes_field(out, field,
                  std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(s.data()), s.size()));
}

// Reads the fields of one message, checking every length against the bytes
// left, so that no input reads outside the buffer.
class WireReader {
 public:
  explicit WireReader(std::span<const uint8_t> bytes) : bytes_(bytes) {}

  // The next field, or false at the end or (with `error` set) on bad bytes.
  // A length-delimited field's bytes are in `payload`, a varint's value in
  // `value`; fixed-width fields are skipped over but still returned.
  bool next(int& field, int& wire_type, uint64_t& value, std::span<const uint8_t>& payload) {
    if (pos_ == bytes_.size()) return false;
    uint64_t tag = 0;
    if (!varint(tag)) return false;
    field = int(std::min<uint64_t>(tag >> 3, 1u << 29));
    wire_type = int(tag & 7);
    if (field == 0) return fail("field number 0");
    switch (wire_type) {
      case kVarint:
        return varint(value);
      case kFixed64:
        return skip(8);
      case kFixed32:
        return skip(4);
      case kLengthDelimited: {
        uint64_t n = 0;
        if (!varint(n)) return false;
        if (n > bytes_.size() - pos_) return fail("a field longer than the message");
        payload = bytes_.subspan(pos_, size_t(n));
        pos_ += size_t(n);
        return true;
      }
      default:
        return fail("unsupported wire type " + std::to_string(wire_type));
    }
  }

  const std::string& error() const { return error_; }

 private:
  bool varint(uint64_t& v) {
    v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (pos_ == bytes_.size()) return fail("truncated varint");
      const uint8_t b = bytes_[pos_++];
      v |= uint64_t(b & 0x7f) << shift;
      if (!(b & 0x80)) return true;
    }
    return fail("varint longer than 10 bytes");
  }
  bool skip(size_t n) {
    if (n > bytes_.size() - pos_) return fail("truncated fixed-width field");
    pos_ += n;
    return true;
  }
  bool fail(std::string why) {
    error_ = std::move(why);
    return false;
  }

  std::span<const uint8_t> bytes_;
  size_t pos_ = 0;
  std::string error_;
};

std::string_view as_text(std::span<const uint8_t> b) {
  return {reinterpret_cast<const char*>(b.data()), b.size()};
}

// The Digest message `bytes`, or nullopt with `why`.
std::optional<RemoteDigest> decode_digest(std::span<const uint8_t> bytes, uint64_t max_size,
                                          std::string& why) {
  WireReader r(bytes);
  RemoteDigest d;
  bool has_hash = false;
  int field = 0, type = 0;
  uint64_t value = 0;
  std::span<const uint8_t> payload;
  while (r.next(field, type, value, payload)) {
    if (field == 1 && type == kLengthDelimited) {
      d.hash = std::string(as_text(payload));
      has_hash = true;
    } else if (field == 2 && type == kVarint) {
      d.size = value;
    } else if (field == 1 || field == 2) {
      why = "digest field " + std::to_string(field) + " has the wrong wire type";
      return std::nullopt;
    }
  }
  if (!r.error().empty()) {
    why = "digest: " + r.error();
    return std::nullopt;
  }
  if (!has_hash || d.hash.size() != 64 || !is_lower_hex(d.hash)) {
    why = "digest hash is not 64 lowercase hex digits";
    return std::nullopt;
  }
  // size_bytes is an int64: a negative one arrives as a huge varint.
  if (d.size > max_size) {
    why =
        fmt::format("digest size {} is more than the {} bytes allowed", int64_t(d.size), max_size);
    return std::nullopt;
  }
  return d;
}

}  // namespace

// --- URL ---

std::string RemoteUrl::text() const {
  const bool v6 = host.find(':') != std::string::npos;
  return fmt::format("http://{}{}{}:{}{}", v6 ? "[" : "", host, v6 ? "]" : "", port, prefix);
}

std::optional<RemoteUrl> parse_remote_url(std::string_view text, std::string& why) {
  auto starts_with_nocase = [&](std::string_view p) {
    return text.size() >= p.size() &&
           std::equal(p.begin(), p.end(), text.begin(), [](char a, char b) {
             return std::tolower(static_cast<unsigned char>(a)) ==
                    std::tolower(static_cast<unsigned char>(b));
           });
  };
  if (starts_with_nocase("https://")) {
    why = "https:// is not supported; use an http:// URL (a TLS proxy on the same host, for one)";
    return std::nullopt;
  }
  if (!starts_with_nocase("http://")) {
    why = "not an http:// URL";
    return std::nullopt;
  }
  std::string_view rest = text.substr(7);
  if (rest.find_first_of("?#") != std::string_view::npos) {
    why = "a query or fragment is not supported";
    return std::nullopt;
  }
  const size_t slash = rest.find('/');
  std::string_view authority = rest.substr(0, slash);
  std::string_view path = slash == std::string_view::npos ? "" : rest.substr(slash);
  if (authority.find('@') != std::string_view::npos) {
    why = "credentials in the URL are not supported";
    return std::nullopt;
  }
  RemoteUrl url;
  std::string_view port;
  if (!authority.empty() && authority[0] == '[') {
    const size_t close = authority.find(']');
    if (close == std::string_view::npos) {
      why = "unterminated [IPv6 address]";
      return std::nullopt;
    }
    std::string_view ip = authority.substr(1, close - 1);
    if (ip.empty() || !std::all_of(ip.begin(), ip.end(), [](char c) {
          return std::isxdigit(static_cast<unsigned char>(c)) || c == ':' || c == '.';
        })) {
      why = "not an IPv6 address: [" + std::string(ip) + "]";
      return std::nullopt;
    }
    url.host = std::string(ip);
    std::string_view after = authority.substr(close + 1);
    if (!after.empty() && after[0] != ':') {
      why = "unexpected text after ]";
      return std::nullopt;
    }
    if (!after.empty()) port = after.substr(1);
    if (!after.empty() && port.empty()) port = "-";
  } else {
    const size_t colon = authority.find(':');
    url.host = std::string(authority.substr(0, colon));
    if (colon != std::string_view::npos) port = authority.substr(colon + 1);
    if (colon != std::string_view::npos && port.empty()) port = "-";
    if (url.host.empty()) {
      why = "no host";
      return std::nullopt;
    }
    if (!std::all_of(url.host.begin(), url.host.end(), is_host_char)) {
      why = "not a host name: " + url.host;
      return std::nullopt;
    }
  }
  if (!port.empty()) {
    int p = 0;
    bool digits = port.size() <= 5;
    for (char c : port) {
      digits = digits && c >= '0' && c <= '9';
      if (digits) p = p * 10 + (c - '0');
    }
    if (!digits || p < 1 || p > 65535) {
      why = "port is not a number from 1 to 65535: " + std::string(port);
      return std::nullopt;
    }
    url.port = p;
  }
  if (!std::all_of(path.begin(), path.end(), is_path_char)) {
    why = "the path holds characters a URL path cannot: " + std::string(path);
    return std::nullopt;
  }
  while (!path.empty() && path.back() == '/') path.remove_suffix(1);
  url.prefix = std::string(path);
  return url;
}

// --- entries ---

std::string remote_action_key(std::string_view kind, const Hash128& key) {
  std::vector<uint8_t> b;
  constexpr std::string_view kDomain = "kiln remote cache entry v1";
  b.insert(b.end(), kDomain.begin(), kDomain.end());
  b.push_back(0);
  b.insert(b.end(), kind.begin(), kind.end());
  b.push_back(0);
  for (uint64_t half : {key.hi, key.lo})
    for (int shift = 56; shift >= 0; shift -= 8) b.push_back(uint8_t(half >> shift));
  return sha256_hex(b);
}

std::vector<uint8_t> encode_action_result(std::string_view path, const RemoteDigest& digest) {
  std::vector<uint8_t> d;
  put_string_field(d, 1, digest.hash);
  put_varint(d, 2 << 3 | kVarint);
  put_varint(d, digest.size);
  std::vector<uint8_t> file;
  put_string_field(file, 1, path);
  put_bytes_field(file, 2, d);
  std::vector<uint8_t> result;
  put_bytes_field(result, 2, file);
  return result;
}

std::optional<RemoteDigest> decode_action_result(std::span<const uint8_t> bytes,
                                                 std::string_view path, uint64_t max_size,
                                                 std::string& why) {
  WireReader r(bytes);
  int field = 0, type = 0;
  uint64_t value = 0;
  std::span<const uint8_t> payload;
  std::optional<RemoteDigest> found;
  while (r.next(field, type, value, payload)) {
    if (field != 2) continue;
    if (type != kLengthDelimited) {
      why = "output_files has the wrong wire type";
      return std::nullopt;
    }
    WireReader f(payload);
    int ff = 0, ft = 0;
    uint64_t fv = 0;
    std::span<const uint8_t> fp;
    std::optional<std::string_view> file_path;
    std::optional<std::span<const uint8_t>> digest;
    while (f.next(ff, ft, fv, fp)) {
      if (ff == 1 && ft == kLengthDelimited) file_path = as_text(fp);
      if (ff == 2 && ft == kLengthDelimited) digest = fp;
    }
    if (!f.error().empty()) {
      why = "output file: " + f.error();
      return std::nullopt;
    }
    if (found || file_path != path) continue;
    if (!digest) {
      why = "output file " + std::string(path) + " has no digest";
      return std::nullopt;
    }
    found = decode_digest(*digest, max_size, why);
    if (!found) return std::nullopt;
  }
  if (!r.error().empty()) {
    why = "not an ActionResult: " + r.error();
    return std::nullopt;
  }
  if (!found) why = "no output file " + std::string(path);
  return found;
}

// --- client ---

struct RemoteCache::Reply {
  int status = 0;     // 0: no reply
  std::string error;  // why there was no reply
  std::vector<uint8_t> body;
  bool too_large = false;  // the body was longer than allowed; the request was abandoned
};

RemoteCache::RemoteCache(RemoteUrl url, RemoteOptions options, WarningFn on_warning)
    : url_(std::move(url)), options_(options), on_warning_(std::move(on_warning)) {}

RemoteCache::~RemoteCache() = default;

void RemoteCache::warn(const std::string& message) {
  if (!on_warning_) return;
  std::lock_guard lock(warn_mutex_);
  on_warning_("remote cache " + url_.text() + ": " + message);
}

void RemoteCache::note_failure(const std::string& message) {
  // Requests still in flight when the remote was switched off fail quietly:
  // the switch-off was the last word on it.
  if (switched_off_) return;
  warn(message);
  if (++failures_in_a_row_ >= options_.max_failures_in_a_row && !switched_off_.exchange(true))
    warn(fmt::format("switched off for the rest of this run after {} failed requests in a row",
                     failures_in_a_row_.load()));
}

std::unique_ptr<httplib::Client> RemoteCache::connect() const {
  auto client = std::make_unique<httplib::Client>(url_.host, url_.port);
  client->set_connection_timeout(options_.connect_timeout);
  client->set_read_timeout(options_.io_timeout);
  client->set_write_timeout(options_.io_timeout);
  // A get asks for the /ac/ entry, then the blob: one connection for both.
  client->set_keep_alive(true);
  // Requests are small and answered at once: do not wait to fill packets.
  client->set_tcp_nodelay(true);
  return client;
}

RemoteCache::Reply RemoteCache::send(httplib::Client& client, const std::string& method,
                                     const std::string& path, std::span<const uint8_t> body,
                                     uint64_t max_reply_bytes) {
  Reply r;
  for (int attempt = 0;; ++attempt) {
    r = Reply{};
    httplib::Result res = [&] {
      if (method == "GET")
        return client.Get(
            path, httplib::Headers{},
            [&](const httplib::Response& head) {
              r.status = head.status;
              return true;
            },
            [&](const char* data, size_t n) {
              if (r.status != 200) return true;  // an error page: not kept
              if (n > max_reply_bytes - r.body.size()) {
                r.too_large = true;
                return false;
              }
              r.body.insert(r.body.end(), data, data + n);
              return true;
            });
      if (method == "HEAD") return client.Head(path);
      return client.Put(path, reinterpret_cast<const char*>(body.data()), body.size(),
                        "application/octet-stream");
    }();
    if (r.too_large) return r;
    if (res) {
      r.status = res->status;
      if (r.status < 500) {
        failures_in_a_row_ = 0;
        return r;
      }
      r.error = fmt::format("HTTP {}", r.status);
    } else {
      r.status = 0;
      r.error = describe(res.error());
    }
    // Every failed attempt counts towards switching the remote off; only the
    // last one of a request is worth a warning.
    const bool retry = attempt < options_.retries && !switched_off_ &&
                       failures_in_a_row_ + 1 < options_.max_failures_in_a_row;
    if (!retry) {
      note_failure(fmt::format(
          "{} {}: {}{}; {}", method, path, r.error,
          attempt > 0 ? fmt::format(" (after {} attempts)", attempt + 1) : std::string(),
          method == "GET" ? "baking locally" : "not uploaded"));
      return r;
    }
    ++failures_in_a_row_;
    std::this_thread::sleep_for(options_.backoff * (attempt + 1));
  }
}

std::optional<std::vector<uint8_t>> RemoteCache::get(std::string_view kind, const Hash128& key) {
  if (switched_off_) return std::nullopt;
  try {
    std::unique_ptr<httplib::Client> client = connect();
    const std::string ac_path = url_.prefix + "/ac/" + remote_action_key(kind, key);
    Reply ac = send(*client, "GET", ac_path, {}, kMaxActionResultBytes);
    if (ac.status == 0 || ac.status >= 500 || ac.status == 404) return std::nullopt;
    if (ac.too_large || ac.status != 200) {
      note_failure(fmt::format("GET {}: {}; baking locally", ac_path,
                               ac.too_large ? "reply too large for an ActionResult"
                                            : fmt::format("HTTP {}", ac.status)));
      return std::nullopt;
    }
    std::string why;
    std::optional<RemoteDigest> digest =
        decode_action_result(ac.body, "kiln/" + std::string(kind), options_.max_blob_bytes, why);
    if (!digest) {
      note_failure(
          fmt::format("GET {}: not an entry kiln reads ({}); baking locally", ac_path, why));
      return std::nullopt;
    }
    const std::string cas_path = url_.prefix + "/cas/" + digest->hash;
    Reply cas = send(*client, "GET", cas_path, {}, digest->size);
    if (cas.status == 0 || cas.status >= 500) return std::nullopt;
    // The server dropped the blob but kept the entry: a plain miss.
    if (cas.status == 404) return std::nullopt;
    if (cas.too_large || cas.status != 200) {
      note_failure(fmt::format(
          "GET {}: {}; not used", cas_path,
          cas.too_large ? fmt::format("more than the {} bytes of its digest", digest->size)
                        : fmt::format("HTTP {}", cas.status)));
      return std::nullopt;
    }
    if (cas.body.size() != digest->size || sha256_hex(cas.body) != digest->hash) {
      note_failure(fmt::format("GET {}: {} bytes that do not match their digest; not used",
                               cas_path, cas.body.size()));
      return std::nullopt;
    }
    return std::move(cas.body);
  } catch (const std::exception& e) {
    note_failure(fmt::format("lookup failed: {}; baking locally", e.what()));
  } catch (...) {
    note_failure("lookup failed; baking locally");
  }
  return std::nullopt;
}

bool RemoteCache::put(std::string_view kind, const Hash128& key, std::span<const uint8_t> bytes) {
  if (options_.read_only || switched_off_) return false;
  try {
    std::unique_ptr<httplib::Client> client = connect();
    const RemoteDigest digest{sha256_hex(bytes), bytes.size()};
    const std::string cas_path = url_.prefix + "/cas/" + digest.hash;
    Reply head = send(*client, "HEAD", cas_path, {}, 0);
    if (head.status == 0 || head.status >= 500) return false;
    if (head.status != 200) {
      Reply up = send(*client, "PUT", cas_path, bytes, 0);
      if (up.status == 0 || up.status >= 500) return false;
      if (up.status < 200 || up.status > 299) {
        note_failure(fmt::format("PUT {}: HTTP {}; not stored", cas_path, up.status));
        return false;
      }
    }
    const std::string ac_path = url_.prefix + "/ac/" + remote_action_key(kind, key);
    Reply ac =
        send(*client, "PUT", ac_path, encode_action_result("kiln/" + std::string(kind), digest), 0);
    if (ac.status == 0 || ac.status >= 500) return false;
    if (ac.status < 200 || ac.status > 299) {
      note_failure(fmt::format("PUT {}: HTTP {}; not stored", ac_path, ac.status));
      return false;
    }
    return true;
  } catch (const std::exception& e) {
    note_failure(fmt::format("upload failed: {}", e.what()));
  } catch (...) {
    note_failure("upload failed");
  }
  return false;
}

// --- tiers ---

TieredCache::TieredCache(LocalCache& local, RemoteCache& remote,
                         std::set<std::string, std::less<>> local_kinds)
    : local_(local), remote_(remote), local_kinds_(std::move(local_kinds)) {}

bool TieredCache::put(std::string_view kind, const Hash128& key, std::span<const uint8_t> bytes) {
  const bool stored = local_.put(kind, key, bytes);
  if (!local_kinds_.count(kind)) remote_.put(kind, key, bytes);
  return stored;
}

std::optional<std::vector<uint8_t>> TieredCache::get(std::string_view kind, const Hash128& key) {
  if (std::optional<std::vector<uint8_t>> bytes = local_.get(kind, key)) return bytes;
  if (local_kinds_.count(kind)) return std::nullopt;
  std::optional<std::vector<uint8_t>> bytes = remote_.get(kind, key);
  if (bytes) local_.put(kind, key, *bytes);
  return bytes;
}

std::filesystem::path TieredCache::entry_path(std::string_view kind, const Hash128& key) const {
  return local_.entry_path(kind, key);
}

}  // namespace kiln
