// The HTTP API of `kiln serve` (baker/serve/openapi.json describes it) over a
// BakeService.
#pragma once

#include <string>

#include <httplib.h>

#include "baker/serve/bake_service.h"

namespace kiln {

struct ApiOptions {
  // Every request but GET /v1/health must carry `Authorization: Bearer
  // <token>`; empty: no token is asked for.
  std::string token;
  uint64_t max_body = 64ull << 20;  // larger request bodies are refused (413)
};

// Adds the routes, the token check and JSON error bodies to `server`;
// `service` must outlive it.
void add_api_routes(httplib::Server& server, BakeService& service, const ApiOptions& opts);

// The OpenAPI 3 description served at /v1/openapi.json.
const std::string& openapi_document();

}  // namespace kiln
