#include "baker/cache/value_codec.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <memory>
#include <string>
#include <type_traits>

#define XXH_INLINE_ALL
#include <xxhash.h>
#include <zstd.h>

namespace kiln {

// Fields and array elements are written by copying host values.
static_assert(std::endian::native == std::endian::little);

namespace {

constexpr char kMagic[7] = {'K', 'I', 'L', 'N', 'V', 'A', 'L'};
// RFC 8878's Block_Maximum_Size: a zstd block (3 header bytes at least)
// never decompresses to more.
constexpr uint64_t kZstdBlockMax = 128 * 1024;
constexpr int kSlots = 5;

// The bytes store these enums' numbers: renumbering one needs a new
// kValueCodecVersion.
static_assert(int(ValueType::texture) == 0 && int(ValueType::mesh) == 1 &&
              int(ValueType::material) == 2);
static_assert(int(StorageFormat::automatic) == 0 && int(StorageFormat::bc5) == 7);
static_assert(int(Material::AlphaMode::auto_) == 0 && int(Material::AlphaMode::blend) == 3);

// Array elements go out as their raw bytes, so they must be nothing but
// fixed-width fields without padding.
template <class T, size_t Fields>
constexpr bool packed_fields = std::is_trivially_copyable_v<T> && sizeof(T) == 4 * Fields;
static_assert(packed_fields<glm::vec2, 2> && packed_fields<glm::vec3, 3> &&
              packed_fields<glm::vec4, 4> && packed_fields<EdgeCrease, 3>);

std::string str(uint64_t v) {
  return std::to_string(v);
}

[[noreturn]] void fail(const std::string& why) {
  throw ValueCodecError(why);
}

// Compresses one zstd frame from pieces of input onto the end of `out`, so
// that no copy of the whole payload is ever made: faulting in fresh pages for
// one doubled the time of a large mesh's encode (tests/bench/cache_bench.cpp).
struct FrameWriter {
  ZSTD_CCtx* cctx;
  std::vector<uint8_t>* out;

  void feed(const void* p, size_t n, ZSTD_EndDirective mode) {
    // A block's worth, reused by every call on the thread.
    thread_local const std::unique_ptr<uint8_t[]> stage =
        std::make_unique_for_overwrite<uint8_t[]>(ZSTD_CStreamOutSize());
    ZSTD_inBuffer in{p, n, 0};
    for (;;) {
      ZSTD_outBuffer o{stage.get(), ZSTD_CStreamOutSize(), 0};
      const size_t r = ZSTD_compressStream2(cctx, &o, &in, mode);
      if (ZSTD_isError(r)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(r));
      out->insert(out->end(), stage.get(), stage.get() + o.pos);
      if (mode == ZSTD_e_end ? r == 0 : in.pos == in.size) return;
    }
  }
};

// Takes payload bytes: only counts them while `frame` is null (one pass sizes
// the payload for the header), else also hashes and compresses them.
struct Writer {
  FrameWriter* frame = nullptr;
  XXH3_state_t* hash = nullptr;
  uint64_t size = 0;

  void bytes(const void* p, size_t n) {
    size += n;
    if (!frame || n == 0) return;
    XXH3_64bits_update(hash, p, n);
    frame->feed(p, n, ZSTD_e_continue);
  }
  void u8(uint8_t v) { bytes(&v, 1); }
  void u32(uint32_t v) { bytes(&v, 4); }
  void u64(uint64_t v) { bytes(&v, 8); }
  void f32(float v) { bytes(&v, 4); }
  template <class T>
  void array(const std::vector<T>& v) {
    u64(v.size());
    bytes(v.data(), v.size() * sizeof(T));
  }
};

// Reads the checksummed payload. Every read is bounds-checked, and a count
// is checked against the bytes left before anything is allocated for it.
struct Reader {
  const uint8_t* p;
  size_t left;

  void take(void* dst, size_t n, const char* what) {
    if (n > left) fail(std::string("payload ends inside ") + what);
    if (n > 0) std::memcpy(dst, p, n);
    p += n;
    left -= n;
  }
  uint8_t u8(const char* what) {
    uint8_t v;
    take(&v, 1, what);
    return v;
  }
  bool flag(const char* what) {
    const uint8_t v = u8(what);
    if (v > 1) fail(std::string(what) + " is " + str(v) + ", not 0 or 1");
    return v != 0;
  }
  uint32_t u32(const char* what) {
    uint32_t v;
    take(&v, 4, what);
    return v;
  }
  uint64_t u64(const char* what) {
    uint64_t v;
    take(&v, 8, what);
    return v;
  }
  float f32(const char* what) {
    float v;
    take(&v, 4, what);
    return v;
  }
  template <class T>
  void array(std::vector<T>& v, const char* what) {
    const uint64_t n = u64(what);
    if (n > left / sizeof(T))
      fail(std::string(what) + " claims " + str(n) + " elements of " + str(sizeof(T)) +
           " bytes but " + str(left) + " payload bytes are left");
    v.resize(size_t(n));
    take(v.data(), size_t(n) * sizeof(T), what);
  }
};

// Why decode would reject the texture, or empty.
std::string texture_error(const Texture& t) {
  if (t.width < 0 || t.height < 0 || t.width > kTextureSideCeiling ||
      t.height > kTextureSideCeiling)
    return "texture size " + std::to_string(t.width) + "x" + std::to_string(t.height) +
           " is outside 0.." + std::to_string(kTextureSideCeiling);
  if (t.rgba.size() != size_t(t.width) * size_t(t.height) * 4)
    return "texture " + std::to_string(t.width) + "x" + std::to_string(t.height) + " holds " +
           str(t.rgba.size()) + " channels, not width * height * 4";
  if (uint8_t(t.storage.format) > uint8_t(StorageFormat::bc5))
    return "texture storage format " + str(uint8_t(t.storage.format)) + " is unknown";
  return {};
}

// Why decode would reject the material's own fields, or empty.
std::string material_error(const Material& m) {
  if (uint8_t(m.alpha_mode) > uint8_t(Material::AlphaMode::blend))
    return "material alpha mode " + str(uint8_t(m.alpha_mode)) + " is unknown";
  return {};
}

// The slots in payload order.
std::array<const MaterialTexture*, kSlots> slots(const Material& m) {
  return {&m.base_color, &m.metallic_roughness, &m.normal, &m.occlusion, &m.emissive};
}
std::array<MaterialTexture*, kSlots> slots(Material& m) {
  return {&m.base_color, &m.metallic_roughness, &m.normal, &m.occlusion, &m.emissive};
}

void write_texture(Writer& w, const Texture& t) {
  w.u32(uint32_t(t.width));
  w.u32(uint32_t(t.height));
  w.u8(uint8_t(t.storage.format));
  w.u8(t.storage.mips ? 1 : 0);
  w.array(t.rgba);
}

void write_mesh(Writer& w, const Mesh& m) {
  w.array(m.positions);
  w.array(m.vertex_selected);
  w.array(m.face_begin);
  w.array(m.corner_vertex);
  w.array(m.corner_normal);
  w.array(m.corner_tangent);
  w.array(m.corner_uv0);
  w.array(m.corner_uv1);
  w.array(m.corner_color);
  w.array(m.face_material);
  w.array(m.face_selected);
  w.array(m.creases);
}

void write_material(Writer& w, const Material& m) {
  w.u64(m.name.size());
  w.bytes(m.name.data(), m.name.size());
  for (int i = 0; i < 4; ++i) w.f32(m.base_color_factor[i]);
  w.f32(m.metallic_factor);
  w.f32(m.roughness_factor);
  for (int i = 0; i < 3; ++i) w.f32(m.emissive_factor[i]);
  w.f32(m.normal_scale);
  w.f32(m.occlusion_strength);
  w.u8(m.double_sided ? 1 : 0);
  w.u8(uint8_t(m.alpha_mode));
  w.f32(m.alpha_cutoff);
  const auto s = slots(m);
  for (int i = 0; i < kSlots; ++i) {
    w.u64(s[i]->hash.hi);
    w.u64(s[i]->hash.lo);
    int shared = -1;
    for (int j = 0; j < i && shared < 0 && s[i]->texture; ++j)
      if (s[j]->texture == s[i]->texture) shared = j;
    if (!s[i]->texture) {
      w.u8(0);
    } else if (shared >= 0) {
      w.u8(2);
      w.u8(uint8_t(shared));
    } else {
      w.u8(1);
      write_texture(w, *s[i]->texture);
    }
  }
}

void write_value(Writer& w, const Value& v) {
  if (const auto* t = std::get_if<std::shared_ptr<Texture>>(&v))
    write_texture(w, **t);
  else if (const auto* m = std::get_if<std::shared_ptr<Mesh>>(&v))
    write_mesh(w, **m);
  else
    write_material(w, *std::get<std::shared_ptr<Material>>(v));
}

// Why the value cannot be encoded (null, or decode would reject it), or empty.
std::string encode_error(const Value& v) {
  if (std::visit([](const auto& p) { return !p; }, v)) return "null value";
  if (const auto* t = std::get_if<std::shared_ptr<Texture>>(&v)) return texture_error(**t);
  if (const auto* m = std::get_if<std::shared_ptr<Mesh>>(&v)) return mesh_consistency_error(**m);
  const Material& m = *std::get<std::shared_ptr<Material>>(v);
  std::string err = material_error(m);
  for (const MaterialTexture* s : slots(m))
    if (err.empty() && s->texture) err = texture_error(*s->texture);
  return err;
}

std::shared_ptr<Texture> read_texture(Reader& r) {
  auto t = std::make_shared<Texture>();
  const uint32_t width = r.u32("texture width");
  const uint32_t height = r.u32("texture height");
  if (width > uint32_t(kTextureSideCeiling) || height > uint32_t(kTextureSideCeiling))
    fail("texture size " + str(width) + "x" + str(height) + " is outside 0.." +
         str(kTextureSideCeiling));
  t->width = int(width);
  t->height = int(height);
  t->storage.format = StorageFormat(r.u8("texture storage format"));
  t->storage.mips = r.flag("texture mips flag");
  r.array(t->rgba, "texture pixels");
  if (std::string err = texture_error(*t); !err.empty()) fail(err);
  return t;
}

std::shared_ptr<Mesh> read_mesh(Reader& r) {
  auto m = std::make_shared<Mesh>();
  r.array(m->positions, "mesh positions");
  r.array(m->vertex_selected, "mesh vertex_selected");
  r.array(m->face_begin, "mesh face_begin");
  r.array(m->corner_vertex, "mesh corner_vertex");
  r.array(m->corner_normal, "mesh corner_normal");
  r.array(m->corner_tangent, "mesh corner_tangent");
  r.array(m->corner_uv0, "mesh corner_uv0");
  r.array(m->corner_uv1, "mesh corner_uv1");
  r.array(m->corner_color, "mesh corner_color");
  r.array(m->face_material, "mesh face_material");
  r.array(m->face_selected, "mesh face_selected");
  r.array(m->creases, "mesh creases");
  if (std::string err = mesh_consistency_error(*m); !err.empty()) fail("inconsistent mesh: " + err);
  return m;
}

std::shared_ptr<Material> read_material(Reader& r) {
  auto m = std::make_shared<Material>();
  const uint64_t name_size = r.u64("material name size");
  if (name_size > r.left)
    fail("material name claims " + str(name_size) + " bytes but " + str(r.left) +
         " payload bytes are left");
  m->name.resize(size_t(name_size));
  r.take(m->name.data(), m->name.size(), "material name");
  for (int i = 0; i < 4; ++i) m->base_color_factor[i] = r.f32("base_color_factor");
  m->metallic_factor = r.f32("metallic_factor");
  m->roughness_factor = r.f32("roughness_factor");
  for (int i = 0; i < 3; ++i) m->emissive_factor[i] = r.f32("emissive_factor");
  m->normal_scale = r.f32("normal_scale");
  m->occlusion_strength = r.f32("occlusion_strength");
  m->double_sided = r.flag("material double_sided flag");
  m->alpha_mode = Material::AlphaMode(r.u8("material alpha mode"));
  m->alpha_cutoff = r.f32("alpha_cutoff");
  if (std::string err = material_error(*m); !err.empty()) fail(err);
  const auto s = slots(*m);
  for (int i = 0; i < kSlots; ++i) {
    s[i]->hash.hi = r.u64("material texture hash");
    s[i]->hash.lo = r.u64("material texture hash");
    const uint8_t kind = r.u8("material texture kind");
    if (kind == 1) {
      s[i]->texture = read_texture(r);
    } else if (kind == 2) {
      const uint8_t j = r.u8("material shared texture slot");
      if (j >= i || !s[j]->texture)
        fail("material slot " + str(i) + " shares slot " + str(j) + ", not an earlier texture");
      s[i]->texture = s[j]->texture;
    } else if (kind != 0) {
      fail("material slot " + str(i) + " has unknown kind " + str(kind));
    }
  }
  return m;
}

struct CCtxDeleter {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};
struct DCtxDeleter {
  void operator()(ZSTD_DCtx* c) const { ZSTD_freeDCtx(c); }
};

// One context per thread: values are encoded and decoded from parallel ops,
// and a context keeps its tables between calls.
ZSTD_CCtx* thread_cctx() {
  thread_local std::unique_ptr<ZSTD_CCtx, CCtxDeleter> cctx(ZSTD_createCCtx());
  if (!cctx) throw std::bad_alloc();
  return cctx.get();
}
ZSTD_DCtx* thread_dctx() {
  thread_local std::unique_ptr<ZSTD_DCtx, DCtxDeleter> dctx(ZSTD_createDCtx());
  if (!dctx) throw std::bad_alloc();
  return dctx.get();
}

uint64_t load_u64(const uint8_t* p) {
  uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}

// The uncompressed payload size the header records, after checking it against
// the zstd frame that follows: the frame must record the same size, span the
// rest of the bytes exactly and have enough blocks to hold that many bytes, so
// a forged size is rejected before anything is allocated for it.
uint64_t checked_payload_size(std::span<const uint8_t> bytes) {
  const uint64_t size = load_u64(bytes.data() + 9);
  if (size > kMaxValuePayload)
    fail("header claims a " + str(size) + "-byte payload, more than the " + str(kMaxValuePayload) +
         " allowed");
  const std::span<const uint8_t> frame = bytes.subspan(kValueHeaderSize);
  const unsigned long long content = ZSTD_getFrameContentSize(frame.data(), frame.size());
  if (content == ZSTD_CONTENTSIZE_ERROR) fail("the payload is not a zstd frame");
  if (content == ZSTD_CONTENTSIZE_UNKNOWN) fail("the zstd frame does not record its size");
  if (content != size)
    fail("the zstd frame holds " + str(content) + " bytes, the header says " + str(size));
  const size_t frame_size = ZSTD_findFrameCompressedSize(frame.data(), frame.size());
  if (ZSTD_isError(frame_size))
    fail(std::string("truncated or malformed zstd frame: ") + ZSTD_getErrorName(frame_size));
  if (frame_size != frame.size())
    fail(str(frame.size() - frame_size) + " bytes follow the zstd frame");
  if (size > (frame.size() / 3) * kZstdBlockMax)
    fail("a " + str(frame.size()) + "-byte zstd frame cannot hold the " + str(size) +
         " bytes it claims");
  return size;
}

}  // namespace

std::vector<uint8_t> encode_value(const Value& v) {
  if (std::string err = encode_error(v); !err.empty())
    throw std::invalid_argument("encode_value: " + err);
  Writer sizing;
  write_value(sizing, v);
  const uint64_t size = sizing.size;
  if (size > kMaxValuePayload)
    throw std::length_error("encode_value: a " + str(size) + "-byte payload is more than " +
                            str(kMaxValuePayload));

  // The checksum goes in once the payload has streamed past.
  const uint8_t type = uint8_t(value_type(v));
  std::vector<uint8_t> out(kValueHeaderSize);
  std::memcpy(out.data(), kMagic, sizeof kMagic);
  out[7] = kValueCodecVersion;
  out[8] = type;
  std::memcpy(out.data() + 9, &size, 8);
  // Worst-case capacity, so the output never moves while it grows; its pages
  // are touched only as zstd writes them, and the slack goes at the end.
  out.reserve(kValueHeaderSize + ZSTD_compressBound(size_t(size)));

  // Explicit single-threaded parameters: the bytes depend only on the value
  // and the zstd version. zstd's own checksum would repeat the XXH3 one; the
  // pledged size goes in the frame header.
  ZSTD_CCtx* cctx = thread_cctx();
  ZSTD_CCtx_reset(cctx, ZSTD_reset_session_and_parameters);
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_compressionLevel, kValueZstdLevel);
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_nbWorkers, 0);
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_contentSizeFlag, 1);
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_checksumFlag, 0);
  ZSTD_CCtx_setPledgedSrcSize(cctx, size);
  XXH3_state_t hash;
  XXH3_INITSTATE(&hash);  // a seeded reset on the stack reads the old seed
  XXH3_64bits_reset_withSeed(&hash, type);
  FrameWriter frame{cctx, &out};
  Writer w{&frame, &hash};
  write_value(w, v);
  frame.feed(nullptr, 0, ZSTD_e_end);
  const uint64_t checksum = XXH3_64bits_digest(&hash);
  std::memcpy(out.data() + 17, &checksum, 8);
  out.shrink_to_fit();  // one copy of the result, for no slack
  return out;
}

Value decode_value(std::span<const uint8_t> bytes) {
  if (bytes.size() < kValueHeaderSize)
    fail(str(bytes.size()) + " bytes, shorter than the " + str(kValueHeaderSize) + "-byte header");
  if (std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) fail("not a kiln value (bad magic)");
  if (bytes[7] != kValueCodecVersion)
    fail("value format version " + str(bytes[7]) + ", this kiln reads " + str(kValueCodecVersion));
  const uint8_t type = bytes[8];
  if (type > uint8_t(ValueType::material)) fail("unknown value type " + str(type));
  const uint64_t size = checked_payload_size(bytes);

  // Not zero-filled: zstd overwrites every byte, or the decode fails.
  const std::unique_ptr<uint8_t[]> payload = std::make_unique_for_overwrite<uint8_t[]>(size);
  const std::span<const uint8_t> frame = bytes.subspan(kValueHeaderSize);
  const size_t n =
      ZSTD_decompressDCtx(thread_dctx(), payload.get(), size, frame.data(), frame.size());
  if (ZSTD_isError(n)) fail(std::string("zstd: ") + ZSTD_getErrorName(n));
  if (n != size) fail("the zstd frame decodes to " + str(n) + " bytes, not " + str(size));
  if (XXH3_64bits_withSeed(payload.get(), size, type) != load_u64(bytes.data() + 17))
    fail("payload checksum mismatch");

  Reader r{payload.get(), size_t(size)};
  Value v;
  switch (ValueType(type)) {
    case ValueType::texture:
      v = read_texture(r);
      break;
    case ValueType::mesh:
      v = read_mesh(r);
      break;
    case ValueType::material:
      v = read_material(r);
      break;
  }
  if (r.left != 0)
    fail(str(r.left) + " payload bytes follow the " + value_type_name(ValueType(type)));
  return v;
}

}  // namespace kiln
