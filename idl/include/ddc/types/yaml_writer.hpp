#pragma once
/// @file
/// Prints any generated IDL type as block YAML, the way `ros2 topic echo` does:
/// nested structs as indented maps, sequences of structs as `- ` items, sequences of scalars in
/// flow style (`[1.0, 2.0]`). Byte sequences longer than kMaxPrintedBytes print as `<N bytes>`.

#include <array>
#include <cstdint>
#include <ostream>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace ddc::types {

class YamlWriter {
 public:
  static constexpr std::size_t kMaxPrintedBytes = 64;

  explicit YamlWriter(std::ostream& out) : out_(out) {}

  /// Writes `key: value` for a scalar, sequence or nested struct (found by ADL as
  /// `to_yaml(YamlWriter&, const T&)`).
  template <class T>
  void field(std::string_view key, const T& value) {
    if constexpr (kIsScalar<T>) {
      line(std::string(key) + ": " + format(value));
    } else if constexpr (kIsSequence<T>) {
      sequence(key, value);
    } else {
      line(std::string(key) + ":");
      indent_ += 2;
      to_yaml(*this, value);
      indent_ -= 2;
    }
  }

  static std::string format(bool value);
  static std::string format(double value);
  static std::string format(float value) { return format(static_cast<double>(value)); }
  static std::string format(const std::string& value);  ///< single-quoted
  template <class I>
    requires std::is_integral_v<I>
  static std::string format(I value) {
    // uint8_t/char print as numbers, not characters.
    if constexpr (std::is_signed_v<I>) return std::to_string(static_cast<long long>(value));
    else return std::to_string(static_cast<unsigned long long>(value));
  }

 private:
  template <class T>
  static constexpr bool kIsScalar = std::is_arithmetic_v<T> || std::is_same_v<T, std::string>;
  template <class T>
  struct SequenceTraits : std::false_type {};
  template <class E, class A>
  struct SequenceTraits<std::vector<E, A>> : std::true_type {};
  template <class E, std::size_t N>
  struct SequenceTraits<std::array<E, N>> : std::true_type {};
  template <class T>
  static constexpr bool kIsSequence = SequenceTraits<T>::value;

  template <class S>
  void sequence(std::string_view key, const S& values) {
    using E = std::decay_t<decltype(*std::begin(values))>;
    if (std::size(values) == 0) {
      line(std::string(key) + ": []");
    } else if constexpr (kIsScalar<E>) {
      if (sizeof(E) == 1 && !std::is_same_v<E, bool> && std::size(values) > kMaxPrintedBytes) {
        line(std::string(key) + ": '<" + std::to_string(std::size(values)) + " bytes>'");
        return;
      }
      std::string text = std::string(key) + ": [";
      bool first = true;
      for (const auto& v : values) {
        text += (first ? "" : ", ") + format(v);
        first = false;
      }
      line(text + "]");
    } else {
      line(std::string(key) + ":");
      for (const auto& v : values) {
        dash_pending_ = true;
        indent_ += 2;
        to_yaml(*this, v);
        indent_ -= 2;
        dash_pending_ = false;
      }
    }
  }

  void line(const std::string& text);

  std::ostream& out_;
  int indent_ = 0;
  bool dash_pending_ = false;  ///< the next line starts a `- ` list item
};

}  // namespace ddc::types
