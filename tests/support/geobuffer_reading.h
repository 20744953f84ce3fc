// Reading values back out of GeoBuffers in tests.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

#include <gtest/gtest.h>
#include <glm/glm.hpp>

#include "packer/geobuffer.h"

namespace kiln::test {

// Float attribute `semantic` of vertex i, as up to four floats (the rest 0);
// NaN, and a test failure, when the layout has no such attribute.
inline glm::vec4 read_attribute(const GeoBuffer& g, uint32_t i, const char* semantic) {
  const VertexAttribute* a = g.layout.find(semantic);
  EXPECT_NE(a, nullptr) << semantic;
  if (!a) return glm::vec4(NAN);
  glm::vec4 v(0.0f);
  std::memcpy(&v[0], g.vertices.data() + size_t(i) * g.layout.stride + a->offset,
              vertex_format_size(a->format));
  return v;
}
inline glm::vec3 read_attribute3(const GeoBuffer& g, uint32_t i, const char* semantic) {
  return glm::vec3(read_attribute(g, i, semantic));
}
inline glm::vec2 read_attribute2(const GeoBuffer& g, uint32_t i, const char* semantic) {
  return glm::vec2(read_attribute(g, i, semantic));
}

// Index i of a GeoBuffer with its own indices.
inline uint32_t index_at(const GeoBuffer& g, size_t i) {
  uint32_t v = 0;
  std::memcpy(&v, g.indices.data() + g.index_size * i, g.index_size);
  return v;
}

}  // namespace kiln::test
