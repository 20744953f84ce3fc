#include "baker/serve/http_api.h"

#include <algorithm>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "baker/serve/http_files.h"

namespace kiln {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kJson = "application/json";

void send_json(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  res.set_content(body.dump(2) + "\n", kJson);
}

void send_error(httplib::Response& res, const ServiceError& e) {
  json body{{"error", e.message}};
  if (!e.errors.empty()) body["errors"] = e.errors;
  if (e.retry_after > 0) res.set_header("Retry-After", std::to_string(e.retry_after));
  send_json(res, e.status, body);
}

void send_error(httplib::Response& res, int status, std::string message) {
  send_error(res, ServiceError{status, std::move(message)});
}

// Compares without stopping at the first difference, so that the time an
// answer takes says nothing about how much of a guessed token was right.
bool same_secret(const std::string& given, const std::string& secret) {
  const bool same_size = given.size() == secret.size();
  const std::string& other = same_size ? secret : given;
  unsigned char diff = same_size ? 0 : 1;
  for (size_t i = 0; i < given.size(); ++i) diff |= uint8_t(given[i]) ^ uint8_t(other[i]);
  return diff == 0;
}

bool parse_flag(const std::string& v, bool& out) {
  if (v == "true" || v == "1" || v.empty()) return out = true, true;
  if (v == "false" || v == "0") return out = false, true;
  return false;
}

// The options of POST /v1/bakes, from its query; every unknown or malformed
// parameter is an error (a misspelt option would otherwise be ignored).
std::optional<ServiceError> parse_request_options(const httplib::Request& req,
                                                  BakeRequestOptions& o) {
  for (const auto& [name, value] : req.params) {
    bool ok = true;
    if (name == "project") {
      o.project = value;
    } else if (name == "jobs") {
      ok = !value.empty() && value.size() <= 4 &&
           std::all_of(value.begin(), value.end(), [](char c) { return c >= '0' && c <= '9'; });
      if (ok) o.jobs = std::stoi(value);
      ok = ok && o.jobs >= 1 && o.jobs <= 1024;
    } else if (name == "gltf") {
      ok = parse_flag(value, o.gltf);
    } else if (name == "preview_draco") {
      ok = parse_flag(value, o.preview_draco);
    } else if (name == "preview_quantize") {
      ok = parse_flag(value, o.preview_quantize);
    } else if (name == "pack_level") {
      o.pack_level = parse_pack_level(value);
      ok = o.pack_level.has_value();
    } else {
      return ServiceError{400, fmt::format("unknown parameter '{}'; expected project, jobs, gltf, "
                                           "preview_draco, preview_quantize or pack_level",
                                           name)};
    }
    if (!ok)
      return ServiceError{400, fmt::format("{}={}: expected {}", name, value,
                                           name == "jobs"         ? "a thread count from 1 to 1024"
                                           : name == "pack_level" ? "fast, default or max"
                                                                  : "true or false")};
  }
  return std::nullopt;
}

// The media type without its parameters, lower case.
std::string media_type(const httplib::Request& req) {
  std::string t = req.get_header_value("Content-Type");
  t = t.substr(0, t.find(';'));
  t.erase(std::remove(t.begin(), t.end(), ' '), t.end());
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
  return t;
}

bool is_tar_type(const std::string& t) {
  static const char* kTypes[] = {
      "application/x-tar", "application/tar",     "application/x-gtar",
      "application/gzip",  "application/x-gzip",  "application/zstd",
      "application/x-xz",  "application/x-bzip2", "application/octet-stream"};
  return std::find(std::begin(kTypes), std::end(kTypes), t) != std::end(kTypes);
}

}  // namespace

void add_api_routes(httplib::Server& svr, BakeService& service, const ApiOptions& opts) {
  svr.set_payload_max_length(opts.max_body);

  const std::string token = opts.token;
  svr.set_pre_routing_handler([token](const httplib::Request& req, httplib::Response& res) {
    if (token.empty() || req.path == "/v1/health")
      return httplib::Server::HandlerResponse::Unhandled;
    const std::string auth = req.get_header_value("Authorization");
    const std::string prefix = "Bearer ";
    if (auth.compare(0, prefix.size(), prefix) == 0 &&
        same_secret(auth.substr(prefix.size()), token))
      return httplib::Server::HandlerResponse::Unhandled;
    res.set_header("WWW-Authenticate", "Bearer realm=\"kiln\"");
    send_error(res, 401,
               auth.empty() ? "this server needs a token: send 'Authorization: Bearer TOKEN'"
                            : "the token is not this server's");
    return httplib::Server::HandlerResponse::Handled;
  });

  // Statuses httplib answers itself (an unknown path, a body over the cap)
  // get a JSON body saying why, like every other error.
  const uint64_t max_body = opts.max_body;
  svr.set_error_handler(httplib::Server::HandlerWithResponse(
      [max_body](const httplib::Request& req, httplib::Response& res) {
        if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
        std::string why;
        if (res.status == 413)
          why = fmt::format("the request body is larger than {} bytes (the server's --max-upload)",
                            max_body);
        else if (res.status == 404)
          why = fmt::format("no such resource: {} {}", req.method, req.path);
        else
          why = fmt::format("the request was refused (HTTP {})", res.status);
        send_error(res, res.status, why);
        return httplib::Server::HandlerResponse::Handled;
      }));

  // A failure inside the service (a full disk, a damaged database) is a 500
  // saying what failed; the server keeps serving.
  svr.set_exception_handler(
      [](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
        std::string why = "unknown error";
        try {
          std::rethrow_exception(ep);
        } catch (const std::exception& e) {
          why = e.what();
        } catch (...) {
        }
        send_error(res, 500, "internal error: " + why);
      });

  svr.Post("/v1/bakes", [&service](const httplib::Request& req, httplib::Response& res) {
    BakeRequestOptions o;
    if (auto e = parse_request_options(req, o)) return send_error(res, *e);
    const std::string type = media_type(req);
    const bool json_body = type == "application/json";
    if (!json_body && !is_tar_type(type))
      return send_error(res, 415,
                        fmt::format("Content-Type '{}': send a project as application/json or a "
                                    "project folder as application/x-tar (optionally gzip, xz, "
                                    "bzip2 or zstd compressed)",
                                    req.get_header_value("Content-Type")));
    std::span<const uint8_t> body(reinterpret_cast<const uint8_t*>(req.body.data()),
                                  req.body.size());
    SubmitResult r = service.submit(body, !json_body, o);
    if (r.error) return send_error(res, *r.error);
    std::optional<json> rec = service.describe(r.id);
    json j = rec ? *rec : json{{"id", r.id}};
    j["coalesced"] = r.coalesced;
    res.set_header("Location", "/v1/bakes/" + r.id);
    send_json(res, r.coalesced ? 200 : 201, j);
  });

  svr.Get("/v1/bakes", [&service](const httplib::Request& req, httplib::Response& res) {
    size_t limit = 100;
    int64_t before = 0;
    for (const auto& [name, value] : req.params) {
      const bool digits =
          !value.empty() && value.size() <= 18 &&
          std::all_of(value.begin(), value.end(), [](char c) { return c >= '0' && c <= '9'; });
      if (name == "limit" && digits && std::stoll(value) >= 1 && std::stoll(value) <= 1000)
        limit = size_t(std::stoll(value));
      else if (name == "before" && digits)
        before = std::stoll(value);
      else
        return send_error(res, 400,
                          fmt::format("{}={}: expected limit=1..1000 or before=SEQ", name, value));
    }
    send_json(res, 200, service.list(limit, before));
  });

  svr.Get(R"(/v1/bakes/([^/]+))", [&service](const httplib::Request& req, httplib::Response& res) {
    std::optional<json> j = service.describe(req.matches[1]);
    if (!j) return send_error(res, 404, fmt::format("no bake '{}'", std::string(req.matches[1])));
    send_json(res, 200, *j);
  });

  svr.Delete(R"(/v1/bakes/([^/]+))",
             [&service](const httplib::Request& req, httplib::Response& res) {
               auto r = service.cancel(req.matches[1]);
               if (auto* e = std::get_if<ServiceError>(&r)) return send_error(res, *e);
               const auto& [status, body] = std::get<std::pair<int, json>>(r);
               send_json(res, status, body);
             });

  svr.Get(R"(/v1/bakes/([^/]+)/files/([^/]+))", [&service](const httplib::Request& req,
                                                           httplib::Response& res) {
    auto r = service.output(req.matches[1], req.matches[2]);
    if (auto* e = std::get_if<ServiceError>(&r)) return send_error(res, *e);
    const fs::path& p = std::get<fs::path>(r);
    if (!send_file(p, res)) return send_error(res, 500, "cannot read " + p.filename().string());
    res.set_header("Content-Disposition", "attachment; filename=\"" + p.filename().string() + "\"");
  });

  svr.Get("/v1/health", [&service](const httplib::Request&, httplib::Response& res) {
    json h = service.health();
    send_json(res, service.accepting() ? 200 : 503, h);
  });

  svr.Get("/metrics", [&service](const httplib::Request&, httplib::Response& res) {
    res.set_content(service.metrics(), "text/plain; version=0.0.4");
  });

  svr.Get("/v1/openapi.json", [](const httplib::Request&, httplib::Response& res) {
    res.set_content(openapi_document(), kJson);
  });
}

}  // namespace kiln
