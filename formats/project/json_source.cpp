#include "formats/project/json_source.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace kiln {

std::string json_pointer_append(const std::string& pointer, std::string_view token) {
  std::string out = pointer;
  out += '/';
  for (char c : token) {
    if (c == '~')
      out += "~0";
    else if (c == '/')
      out += "~1";
    else
      out += c;
  }
  return out;
}

std::string json_pointer_append(const std::string& pointer, size_t index) {
  return pointer + "/" + std::to_string(index);
}

SourcePos JsonDocument::at(const std::string& pointer) const {
  std::string p = pointer;
  for (;;) {
    auto it = value_pos.find(p);
    if (it != value_pos.end()) return it->second;
    size_t slash = p.rfind('/');
    if (slash == std::string::npos) return {};
    p.resize(slash);
  }
}

SourcePos JsonDocument::key_at(const std::string& pointer) const {
  auto it = key_pos.find(pointer);
  return it != key_pos.end() ? it->second : at(pointer);
}

namespace {

struct SyntaxFailure {
  JsonSyntaxError error;
};

class Parser {
 public:
  Parser(std::string_view text, JsonDocument& doc, const JsonLimits& limits)
      : s_(text), doc_(doc), limits_(limits) {}

  void run() {
    skip_space();
    doc_.value = value("", 0);
    skip_space();
    if (i_ < s_.size()) fail("unexpected content after the JSON value");
  }

 private:
  std::string_view s_;
  JsonDocument& doc_;
  const JsonLimits& limits_;
  size_t i_ = 0;
  SourcePos pos_;

  [[noreturn]] void fail(std::string message) { throw SyntaxFailure{{pos_, std::move(message)}}; }

  bool at_end() const { return i_ >= s_.size(); }
  char peek() const { return at_end() ? '\0' : s_[i_]; }

  void advance() {
    unsigned char c = static_cast<unsigned char>(s_[i_++]);
    if (c == '\n') {
      ++pos_.line;
      pos_.col = 1;
    } else if ((c & 0xC0) != 0x80) {
      ++pos_.col;  // continuation bytes do not start a new character
    }
  }

  void skip_space() {
    while (!at_end()) {
      char c = s_[i_];
      if (c == ' ' || c == '\t' || c == '\n' || c == '\r')
        advance();
      else
        break;
    }
  }

  void expect(char c, const char* what) {
    if (peek() != c) fail(std::string("expected ") + what + found());
    advance();
  }

  std::string found() const {
    if (at_end()) return ", found the end of the file";
    unsigned char c = static_cast<unsigned char>(s_[i_]);
    if (c < 0x20 || c >= 0x7f) return ", found byte " + std::to_string(int(c));
    return std::string(", found '") + char(c) + "'";
  }

  nlohmann::json value(const std::string& ptr, int depth) {
    if (depth > limits_.max_depth)
      fail("nesting deeper than " + std::to_string(limits_.max_depth) + " levels");
    doc_.value_pos[ptr] = pos_;
    char c = peek();
    if (c == '{') return object(ptr, depth);
    if (c == '[') return array(ptr, depth);
    if (c == '"') return string();
    if (c == '-' || (c >= '0' && c <= '9')) return number();
    if (literal("true")) return true;
    if (literal("false")) return false;
    if (literal("null")) return nullptr;
    fail("expected a JSON value" + found());
  }

  bool literal(std::string_view word) {
    if (s_.substr(i_, word.size()) != word) return false;
    for (size_t k = 0; k < word.size(); ++k) advance();
    return true;
  }

  nlohmann::json object(const std::string& ptr, int depth) {
    advance();  // '{'
    nlohmann::json obj = nlohmann::json::object();
    skip_space();
    if (peek() == '}') {
      advance();
      return obj;
    }
    for (;;) {
      skip_space();
      if (peek() != '"') fail("expected a member name in double quotes" + found());
      SourcePos key_pos = pos_;
      std::string key = string();
      if (obj.contains(key)) {
        pos_ = key_pos;
        fail("duplicate member name '" + key + "'");
      }
      std::string child = json_pointer_append(ptr, key);
      doc_.key_pos[child] = key_pos;
      skip_space();
      expect(':', "':' after the member name");
      skip_space();
      obj[key] = value(child, depth + 1);
      skip_space();
      if (peek() == ',') {
        advance();
        continue;
      }
      if (peek() == '}') {
        advance();
        return obj;
      }
      fail("expected ',' or '}' in an object" + found());
    }
  }

  nlohmann::json array(const std::string& ptr, int depth) {
    advance();  // '['
    nlohmann::json arr = nlohmann::json::array();
    skip_space();
    if (peek() == ']') {
      advance();
      return arr;
    }
    for (;;) {
      skip_space();
      arr.push_back(value(json_pointer_append(ptr, arr.size()), depth + 1));
      skip_space();
      if (peek() == ',') {
        advance();
        continue;
      }
      if (peek() == ']') {
        advance();
        return arr;
      }
      fail("expected ',' or ']' in an array" + found());
    }
  }

  unsigned hex4() {
    unsigned v = 0;
    for (int k = 0; k < 4; ++k) {
      char c = peek();
      unsigned d;
      if (c >= '0' && c <= '9')
        d = unsigned(c - '0');
      else if (c >= 'a' && c <= 'f')
        d = unsigned(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F')
        d = unsigned(c - 'A' + 10);
      else
        fail("expected four hex digits after \\u" + found());
      v = v * 16 + d;
      advance();
    }
    return v;
  }

  static void append_utf8(std::string& out, unsigned cp) {
    if (cp < 0x80) {
      out += char(cp);
    } else if (cp < 0x800) {
      out += char(0xC0 | (cp >> 6));
      out += char(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += char(0xE0 | (cp >> 12));
      out += char(0x80 | ((cp >> 6) & 0x3F));
      out += char(0x80 | (cp & 0x3F));
    } else {
      out += char(0xF0 | (cp >> 18));
      out += char(0x80 | ((cp >> 12) & 0x3F));
      out += char(0x80 | ((cp >> 6) & 0x3F));
      out += char(0x80 | (cp & 0x3F));
    }
  }

  // Copies one UTF-8 encoded character, rejecting malformed sequences (the
  // json library would otherwise throw later, far from the cause).
  void utf8_char(std::string& out) {
    unsigned char c = static_cast<unsigned char>(s_[i_]);
    int extra;
    unsigned cp;
    if (c < 0x80) {
      extra = 0;
      cp = c;
    } else if ((c & 0xE0) == 0xC0) {
      extra = 1;
      cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      extra = 2;
      cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      extra = 3;
      cp = c & 0x07;
    } else {
      fail("invalid UTF-8 in a string");
    }
    if (i_ + size_t(extra) >= s_.size()) fail("invalid UTF-8 in a string");
    for (int k = 1; k <= extra; ++k) {
      unsigned char cc = static_cast<unsigned char>(s_[i_ + size_t(k)]);
      if ((cc & 0xC0) != 0x80) fail("invalid UTF-8 in a string");
      cp = (cp << 6) | (cc & 0x3F);
    }
    static const unsigned kMin[4] = {0, 0x80, 0x800, 0x10000};
    if (cp < kMin[extra] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF))
      fail("invalid UTF-8 in a string");
    for (int k = 0; k <= extra; ++k) {
      out += s_[i_];
      advance();
    }
  }

  std::string string() {
    advance();  // opening quote
    std::string out;
    for (;;) {
      if (at_end()) fail("unterminated string");
      unsigned char c = static_cast<unsigned char>(s_[i_]);
      if (c == '"') {
        advance();
        return out;
      }
      if (c < 0x20) fail("control character in a string (escape it)");
      if (c != '\\') {
        utf8_char(out);
        continue;
      }
      advance();
      char e = peek();
      if (at_end()) fail("unterminated string");
      advance();
      switch (e) {
        case '"':
          out += '"';
          break;
        case '\\':
          out += '\\';
          break;
        case '/':
          out += '/';
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'n':
          out += '\n';
          break;
        case 'r':
          out += '\r';
          break;
        case 't':
          out += '\t';
          break;
        case 'u': {
          unsigned cp = hex4();
          if (cp >= 0xDC00 && cp <= 0xDFFF) fail("unpaired UTF-16 surrogate in \\u escape");
          if (cp >= 0xD800 && cp <= 0xDBFF) {
            if (peek() != '\\') fail("unpaired UTF-16 surrogate in \\u escape");
            advance();
            if (peek() != 'u') fail("unpaired UTF-16 surrogate in \\u escape");
            advance();
            unsigned lo = hex4();
            if (lo < 0xDC00 || lo > 0xDFFF) fail("unpaired UTF-16 surrogate in \\u escape");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          }
          append_utf8(out, cp);
          break;
        }
        default:
          fail(std::string("invalid escape '\\") + e + "' in a string");
      }
    }
  }

  nlohmann::json number() {
    size_t start = i_;
    bool integral = true;
    if (peek() == '-') advance();
    if (peek() == '0') {
      advance();
    } else if (peek() >= '1' && peek() <= '9') {
      while (peek() >= '0' && peek() <= '9') advance();
    } else {
      fail("expected a digit" + found());
    }
    if (peek() == '.') {
      integral = false;
      advance();
      if (!(peek() >= '0' && peek() <= '9')) fail("expected a digit after '.'" + found());
      while (peek() >= '0' && peek() <= '9') advance();
    }
    if (peek() == 'e' || peek() == 'E') {
      integral = false;
      advance();
      if (peek() == '+' || peek() == '-') advance();
      if (!(peek() >= '0' && peek() <= '9')) fail("expected a digit in the exponent" + found());
      while (peek() >= '0' && peek() <= '9') advance();
    }
    std::string text(s_.substr(start, i_ - start));
    if (integral) {
      errno = 0;
      char* end = nullptr;
      long long v = std::strtoll(text.c_str(), &end, 10);
      if (errno == 0 && end && *end == '\0') return int64_t(v);
    }
    double d = std::strtod(text.c_str(), nullptr);
    if (!std::isfinite(d)) fail("number out of range: " + text);
    return d;
  }
};

}  // namespace

std::optional<JsonSyntaxError> parse_json(std::string_view text, JsonDocument& out,
                                          const JsonLimits& limits) {
  out.value = nullptr;
  out.value_pos.clear();
  out.key_pos.clear();
  if (text.size() > limits.max_bytes)
    return JsonSyntaxError{{1, 1},
                           "file is " + std::to_string(text.size()) +
                               " bytes, more than the limit of " +
                               std::to_string(limits.max_bytes)};
  // A UTF-8 byte order mark is tolerated, as editors on some systems write one.
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  try {
    Parser(text, out, limits).run();
  } catch (const SyntaxFailure& f) {
    out.value = nullptr;
    return f.error;
  }
  return std::nullopt;
}

}  // namespace kiln
