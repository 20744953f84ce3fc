// A cache of bake results shared between machines over HTTP, in the protocol
// of Bazel's HTTP cache (bazel-remote, or any WebDAV server such as nginx):
// GET, PUT and HEAD on <url>/cas/<sha256> for content and <url>/ac/<sha256>
// for the key-to-content mapping (docs/cache.md, "Remote cache").
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "baker/cache/cache_store.h"
#include "baker/cache/local_cache.h"
#include "baker/graph/hash.h"

namespace httplib {
class Client;
}

namespace kiln {

// Where a remote cache is: http://HOST[:PORT][/PREFIX].
struct RemoteUrl {
  std::string host;  // a name or address; an IPv6 address without brackets
  int port = 80;
  std::string prefix;  // "" or "/a/b": no trailing slash
  // The URL as messages show it, normalised: http://host:port/prefix.
  std::string text() const;
};

// `text` as a remote cache URL, or nullopt with `why` (for the user: what is
// wrong with it). Only http:// is supported: https://, credentials, queries
// and fragments are rejected, as is a port outside 1..65535.
std::optional<RemoteUrl> parse_remote_url(std::string_view text, std::string& why);

// The name under /ac/ of the entry (kind, key): SHA-256, as 64 hex digits,
// of a kiln-specific domain string, the kind and the key, so that kiln's
// entries never collide with those of other tools sharing the server.
std::string remote_action_key(std::string_view kind, const Hash128& key);

// The content an /ac/ entry points at.
struct RemoteDigest {
  std::string hash;  // SHA-256, 64 lowercase hex digits
  uint64_t size = 0;
};

// The /ac/ entry for a blob: a Remote Execution API ActionResult protobuf
// holding one OutputFile `path` with its Digest, which bazel-remote accepts.
std::vector<uint8_t> encode_action_result(std::string_view path, const RemoteDigest& digest);

// The digest of OutputFile `path` in an ActionResult, or nullopt with `why`
// when the bytes are not a well-formed ActionResult with such a file and a
// valid digest (hex hash, size at most `max_size`).
std::optional<RemoteDigest> decode_action_result(std::span<const uint8_t> bytes,
                                                 std::string_view path, uint64_t max_size,
                                                 std::string& why);

struct RemoteOptions {
  // Reads only: never PUTs (a job that must not fill a shared cache).
  bool read_only = false;
  std::chrono::milliseconds connect_timeout{2000};
  // Longest wait for the next bytes of a reply or for room to send more.
  std::chrono::milliseconds io_timeout{15000};
  // Further attempts of a request that got no reply or a 5xx, after a pause
  // of `backoff` times the attempt's number.
  int retries = 2;
  std::chrono::milliseconds backoff{200};
  // Failed attempts in a row (anywhere in the run) after which the remote is
  // switched off for the rest of the run, so that a server that is down
  // costs a few timeouts, not some per op.
  int max_failures_in_a_row = 3;
  // Largest blob downloaded; an entry that claims more is a miss.
  uint64_t max_blob_bytes = kDefaultCacheMaxBytes;
};

// The client of one remote cache. Safe for concurrent use: each get or put
// opens its own connection. Never throws and never returns bytes that do not
// match their digest: a server that is down, slow or answers garbage is a
// miss (or an entry not stored) and a warning.
class RemoteCache {
 public:
  using WarningFn = LocalCache::WarningFn;

  // `on_warning` hears each problem as one line naming the URL (serialised).
  RemoteCache(RemoteUrl url, RemoteOptions options = {}, WarningFn on_warning = {});
  ~RemoteCache();

  RemoteCache(const RemoteCache&) = delete;
  RemoteCache& operator=(const RemoteCache&) = delete;

  // The bytes of (kind, key): the /ac/ entry's digest, then the /cas/ blob,
  // checked against that digest's size and SHA-256. Empty on a miss (404 is
  // a quiet one), on any failure, and once the remote is switched off.
  std::optional<std::vector<uint8_t>> get(std::string_view kind, const Hash128& key);

  // Uploads the blob to /cas/ (unless a HEAD finds it there already), then
  // the /ac/ entry pointing at it. Returns whether both were stored; false
  // at once when read-only or switched off.
  bool put(std::string_view kind, const Hash128& key, std::span<const uint8_t> bytes);

  // False once too many requests failed in a row.
  bool enabled() const { return !switched_off_; }

  const RemoteUrl& url() const { return url_; }
  bool read_only() const { return options_.read_only; }

 private:
  struct Reply;
  Reply send(httplib::Client& client, const std::string& method, const std::string& path,
             std::span<const uint8_t> body, uint64_t max_reply_bytes);
  void note_failure(const std::string& message);
  void warn(const std::string& message);
  std::unique_ptr<httplib::Client> connect() const;

  RemoteUrl url_;
  RemoteOptions options_;
  WarningFn on_warning_;
  std::mutex warn_mutex_;
  std::atomic<int> failures_in_a_row_{0};
  std::atomic<bool> switched_off_{false};
};

// The local cache in front of a remote one. get: the local entry, else the
// remote one, which is then stored locally. put: locally, then remotely.
// `local_kinds` never go remote: manifests (`kiln explain`'s data, keyed by
// this machine's project paths) mean nothing elsewhere. Every other kind
// (op results, outputs, pack chunks, PNGs) is content-keyed and shared, so
// that what one machine (or one --shard job) baked, another loads.
class TieredCache final : public CacheStore {
 public:
  TieredCache(LocalCache& local, RemoteCache& remote,
              std::set<std::string, std::less<>> local_kinds = {"manifest"});

  // Returns whether the local cache stored it; the upload's failures are
  // warnings only.
  bool put(std::string_view kind, const Hash128& key, std::span<const uint8_t> bytes) override;
  std::optional<std::vector<uint8_t>> get(std::string_view kind, const Hash128& key) override;
  // The local entry's path, where a remote hit is stored too.
  std::filesystem::path entry_path(std::string_view kind, const Hash128& key) const override;

 private:
  LocalCache& local_;
  RemoteCache& remote_;
  std::set<std::string, std::less<>> local_kinds_;
};

}  // namespace kiln
