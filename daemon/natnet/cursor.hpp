// Bounds-checked little-endian reading over a byte span, and the matching writer.
//
// Every read goes through memcpy from a position that was checked against the end of the
// span first: nothing is ever read through a cast pointer and nothing outside the span is
// touched. The first failure is sticky: it records which field failed, at which byte offset
// (relative to the start of the datagram), and every later read returns zero without reading,
// so a decoder can read a run of fields and check once.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace hoverlink::natnet {

static_assert(std::endian::native == std::endian::little,
              "the NatNet codec assumes a little-endian host, as NatNet itself does");

// Why a packet was rejected. Each kind has its own counter in the client.
enum class ErrorKind : std::uint8_t {
  truncated,            // a field runs past the end of the packet
  bad_count,            // a negative count, or one that cannot fit in the bytes left
  unterminated_string,  // no NUL before the end of the packet
  bad_section_size,     // a 4.1+ section or dataset size that disagrees with its content
  unknown_dataset,      // MODELDEF dataset type unknown in a version without dataset sizes
  trailing_bytes,       // strict mode: bytes left after the last field
  bad_header,           // header payload size disagrees with the datagram
  wrong_message,        // e.g. decode_frame on a MODELDEF
  unsupported_version,  // a NatNet version this decoder does not know
  bad_value,            // a field holds a value the format forbids (e.g. end tag not 0)
};
inline constexpr std::size_t kErrorKindCount = 10;

constexpr std::string_view to_string(ErrorKind k) {
  switch (k) {
    case ErrorKind::truncated:
      return "truncated";
    case ErrorKind::bad_count:
      return "bad_count";
    case ErrorKind::unterminated_string:
      return "unterminated_string";
    case ErrorKind::bad_section_size:
      return "bad_section_size";
    case ErrorKind::unknown_dataset:
      return "unknown_dataset";
    case ErrorKind::trailing_bytes:
      return "trailing_bytes";
    case ErrorKind::bad_header:
      return "bad_header";
    case ErrorKind::wrong_message:
      return "wrong_message";
    case ErrorKind::unsupported_version:
      return "unsupported_version";
    case ErrorKind::bad_value:
      return "bad_value";
  }
  return "unknown";
}

// A rejected packet: what, which field (a static name such as "rigid_body.mean_error"), the
// index of the element within its list when there is one (-1 otherwise), the byte offset
// from the start of the datagram where the field starts, and a kind-specific detail (bytes
// needed for truncated, the count for bad_count, the size for section errors, ...).
struct ParseError {
  ErrorKind kind = ErrorKind::truncated;
  const char* field = "";
  std::int64_t index = -1;
  std::size_t offset = 0;
  std::int64_t detail = 0;

  [[nodiscard]] std::string message() const {
    std::string s(to_string(kind));
    s += " at ";
    s += field;
    if (index >= 0) {
      s += '[' + std::to_string(index) + ']';
    }
    s += ", byte offset " + std::to_string(offset);
    switch (kind) {
      case ErrorKind::truncated:
        s += " (needs " + std::to_string(detail) + " bytes)";
        break;
      case ErrorKind::bad_count:
        s += " (count " + std::to_string(detail) + ")";
        break;
      case ErrorKind::trailing_bytes:
        s += " (" + std::to_string(detail) + " bytes left)";
        break;
      case ErrorKind::bad_section_size:
      case ErrorKind::unknown_dataset:
      case ErrorKind::bad_value:
      case ErrorKind::bad_header:
        s += " (value " + std::to_string(detail) + ")";
        break;
      default:
        break;
    }
    return s;
  }
};

class Cursor {
 public:
  // `bytes` is the readable range; `base` is the offset of bytes[0] within the datagram, so
  // that errors report datagram offsets.
  explicit Cursor(std::span<const std::uint8_t> bytes, std::size_t base = 0)
      : data_(bytes.data()), size_(bytes.size()), base_(base) {}

  [[nodiscard]] bool ok() const { return !failed_; }
  [[nodiscard]] const ParseError& error() const { return error_; }
  [[nodiscard]] std::size_t remaining() const { return size_ - pos_; }
  [[nodiscard]] std::size_t position() const { return pos_; }
  [[nodiscard]] std::size_t offset() const { return base_ + pos_; }  // datagram offset
  [[nodiscard]] const std::uint8_t* here() const { return data_ + pos_; }
  // The element index that errors will carry (-1 for none).
  void set_index(std::int64_t index) { index_ = index; }

  template <class T>
  T read(const char* field) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (failed_) {
      return T{};
    }
    if (remaining() < sizeof(T)) {
      fail(ErrorKind::truncated, field, static_cast<std::int64_t>(sizeof(T)));
      return T{};
    }
    T value;
    std::memcpy(&value, data_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  std::int32_t i32(const char* field) { return read<std::int32_t>(field); }
  std::uint32_t u32(const char* field) { return read<std::uint32_t>(field); }
  std::int16_t i16(const char* field) { return read<std::int16_t>(field); }
  std::uint16_t u16(const char* field) { return read<std::uint16_t>(field); }
  std::uint64_t u64(const char* field) { return read<std::uint64_t>(field); }
  std::uint8_t u8(const char* field) { return read<std::uint8_t>(field); }
  float f32(const char* field) { return read<float>(field); }
  double f64(const char* field) { return read<double>(field); }

  // A count of elements that each take at least `min_element_bytes`: negative counts and
  // counts that cannot fit in the bytes left are rejected here, which bounds every loop and
  // every allocation by the packet size.
  std::int32_t count(const char* field, std::size_t min_element_bytes) {
    const std::size_t at = pos_;
    const std::int32_t n = i32(field);
    if (failed_) {
      return 0;
    }
    if (n < 0 ||
        (min_element_bytes > 0 && static_cast<std::size_t>(n) > remaining() / min_element_bytes)) {
      pos_ = at;
      fail(ErrorKind::bad_count, field, n);
      return 0;
    }
    return n;
  }

  // A NUL-terminated string; the view excludes the NUL and points into the packet.
  std::string_view cstring(const char* field) {
    if (failed_) {
      return {};
    }
    const void* nul = std::memchr(data_ + pos_, 0, remaining());
    if (nul == nullptr) {
      fail(ErrorKind::unterminated_string, field, static_cast<std::int64_t>(remaining()));
      return {};
    }
    const auto len =
        static_cast<std::size_t>(static_cast<const std::uint8_t*>(nul) - (data_ + pos_));
    std::string_view s(reinterpret_cast<const char*>(data_ + pos_), len);
    pos_ += len + 1;
    return s;
  }

  // `n` raw bytes (a view into the packet).
  std::span<const std::uint8_t> bytes(std::size_t n, const char* field) {
    if (failed_) {
      return {};
    }
    if (remaining() < n) {
      fail(ErrorKind::truncated, field, static_cast<std::int64_t>(n));
      return {};
    }
    std::span<const std::uint8_t> s(data_ + pos_, n);
    pos_ += n;
    return s;
  }
  void skip(std::size_t n, const char* field) { (void)bytes(n, field); }

  // Marks the cursor failed (the first failure wins).
  void fail(ErrorKind kind, const char* field, std::int64_t detail = 0) {
    fail_at(kind, field, offset(), detail);
  }
  void fail_at(ErrorKind kind, const char* field, std::size_t datagram_offset,
               std::int64_t detail = 0) {
    if (!failed_) {
      failed_ = true;
      error_ = ParseError{kind, field, index_, datagram_offset, detail};
    }
  }
  // Adopts another cursor's failure (used with sub-cursors over sized sections).
  void adopt(const Cursor& other) {
    if (!failed_ && other.failed_) {
      failed_ = true;
      error_ = other.error_;
    }
  }
  // Moves the position to `pos` (must not exceed the size; used to skip sized sections).
  void seek(std::size_t pos) { pos_ = pos <= size_ ? pos : size_; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t base_;
  std::size_t pos_ = 0;
  std::int64_t index_ = -1;
  bool failed_ = false;
  ParseError error_{};
};

// Appends little-endian fields to a byte vector (the encoders' side of the cursor).
class Writer {
 public:
  explicit Writer(std::vector<std::uint8_t>& out) : out_(out) {}
  template <class T>
  void put(T value) {
    static_assert(std::is_trivially_copyable_v<T>);
    const std::size_t at = out_.size();
    out_.resize(at + sizeof(T));
    std::memcpy(out_.data() + at, &value, sizeof(T));
  }
  void i32(std::int32_t v) { put(v); }
  void u32(std::uint32_t v) { put(v); }
  void i16(std::int16_t v) { put(v); }
  void u16(std::uint16_t v) { put(v); }
  void u64(std::uint64_t v) { put(v); }
  void u8(std::uint8_t v) { put(v); }
  void f32(float v) { put(v); }
  void f64(double v) { put(v); }
  void count(std::size_t n) { i32(static_cast<std::int32_t>(n)); }
  void cstring(std::string_view s) {
    // A NUL inside the string would end it early on the wire: cut it there.
    const auto nul = s.find('\0');
    if (nul != std::string_view::npos) {
      s = s.substr(0, nul);
    }
    out_.insert(out_.end(), s.begin(), s.end());
    out_.push_back(0);
  }
  void raw(std::span<const std::uint8_t> b) { out_.insert(out_.end(), b.begin(), b.end()); }
  // Reserves an int32 to be filled later (section sizes, payload size).
  std::size_t placeholder32() {
    const std::size_t at = out_.size();
    i32(0);
    return at;
  }
  void patch32(std::size_t at, std::int32_t v) { std::memcpy(out_.data() + at, &v, 4); }
  void patch16(std::size_t at, std::uint16_t v) { std::memcpy(out_.data() + at, &v, 2); }
  [[nodiscard]] std::size_t size() const { return out_.size(); }

 private:
  std::vector<std::uint8_t>& out_;
};

}  // namespace hoverlink::natnet
