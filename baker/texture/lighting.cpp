#include "baker/texture/lighting.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

namespace kiln {
namespace {

glm::vec3 to_linear(glm::vec3 c) {
  return {srgb_to_linear(c.r), srgb_to_linear(c.g), srgb_to_linear(c.b)};
}

glm::vec3 decode_normal(const uint16_t* px) {
  const glm::vec3 n(from_unorm16(px[0]) * 2.0f - 1.0f, from_unorm16(px[1]) * 2.0f - 1.0f,
                    from_unorm16(px[2]) * 2.0f - 1.0f);
  const float len = glm::length(n);
  return len > 1e-6f ? n / len : glm::vec3(0.0f, 0.0f, 1.0f);
}

// The light's linear colours and the geometry that does not change per pixel.
struct Prepared {
  Light light;
  glm::vec3 color, ambient, to_light, spot_axis;
  float cos_outer = 0.0f, cos_inner = 1.0f;
};

Prepared prepare(const Light& l) {
  Prepared p;
  p.light = l;
  p.color = to_linear(l.color);
  p.ambient = to_linear(l.ambient);
  const float dl = glm::length(l.direction);
  const glm::vec3 dir = dl > 1e-9f ? l.direction / dl : glm::vec3(0.0f, 0.0f, -1.0f);
  p.to_light = -dir;
  p.spot_axis = dir;
  const float outer = glm::radians(l.cone_angle);
  p.cos_outer = std::cos(outer);
  p.cos_inner = std::cos(outer * (1.0f - std::clamp(l.softness, 0.0f, 1.0f)));
  return p;
}

// Direction to the light and its strength (spot falloff) at texture point uv.
float light_at(const Prepared& p, glm::vec2 uv, glm::vec3& l) {
  if (p.light.type == LightType::directional) {
    l = p.to_light;
    return 1.0f;
  }
  const glm::vec3 d = p.light.position - glm::vec3(uv, 0.0f);
  const float len = glm::length(d);
  l = len > 1e-9f ? d / len : glm::vec3(0.0f, 0.0f, 1.0f);
  if (p.light.type == LightType::point) return 1.0f;
  const float c = glm::dot(-l, p.spot_axis);
  if (p.cos_inner - p.cos_outer <= 1e-7f) return c >= p.cos_outer ? 1.0f : 0.0f;
  const float t = std::clamp((c - p.cos_outer) / (p.cos_inner - p.cos_outer), 0.0f, 1.0f);
  return t * t * (3.0f - 2.0f * t);
}

glm::vec2 uv_of(int x, int y, int w, int h) {
  return {(float(x) + 0.5f) / float(w), 1.0f - (float(y) + 0.5f) / float(h)};
}

template <class F>
void for_rows(int h, F&& f) {
  tbb::parallel_for(
      tbb::blocked_range<int>(0, h, 16),
      [&](const tbb::blocked_range<int>& r) {
        for (int y = r.begin(); y < r.end(); ++y) f(y);
      },
      tbb::static_partitioner());
}

}  // namespace

float srgb_to_linear(float v) {
  v = std::clamp(v, 0.0f, 1.0f);
  return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}

float linear_to_srgb(float v) {
  v = std::clamp(v, 0.0f, 1.0f);
  return v <= 0.0031308f ? v * 12.92f : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

Texture light_normals(const Texture& normals, const Light& light) {
  const int w = normals.width, h = normals.height;
  Texture out(w, h);
  const Prepared p = prepare(light);
  for_rows(h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      glm::vec3 l;
      const float s = light_at(p, uv_of(x, y, w, h), l);
      const float ndl = std::max(0.0f, glm::dot(decode_normal(normals.pixel(x, y)), l));
      const glm::vec3 c = p.ambient + p.color * (ndl * s);
      uint16_t* o = out.pixel(x, y);
      for (int k = 0; k < 3; ++k) o[k] = to_unorm16(linear_to_srgb(c[k]));
      o[3] = 65535;
    }
  });
  return out;
}

void bump_texture(Texture& albedo, const Texture& normals, const Light& light,
                  const Specular& spec) {
  const int w = albedo.width, h = albedo.height;
  const Prepared p = prepare(light);
  const glm::vec3 spec_color = to_linear(spec.color);
  const glm::vec3 view(0.0f, 0.0f, 1.0f);
  for_rows(h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      glm::vec3 l;
      const float s = light_at(p, uv_of(x, y, w, h), l);
      const glm::vec3 n = decode_normal(normals.pixel(x, y));
      const float ndl = std::max(0.0f, glm::dot(n, l));
      glm::vec3 highlight(0.0f);
      if (ndl > 0.0f) {
        const glm::vec3 half = l + view;
        const float hl = glm::length(half);
        if (hl > 1e-6f) {
          const float ndh = std::max(0.0f, glm::dot(n, half / hl));
          highlight = spec_color * p.color * (s * std::pow(ndh, spec.power));
        }
      }
      uint16_t* o = albedo.pixel(x, y);
      for (int k = 0; k < 3; ++k) {
        const float a = srgb_to_linear(from_unorm16(o[k]));
        const float c = a * (p.ambient[k] + p.color[k] * ndl * s) + highlight[k];
        o[k] = to_unorm16(linear_to_srgb(c));
      }
    }
  });
}

}  // namespace kiln
