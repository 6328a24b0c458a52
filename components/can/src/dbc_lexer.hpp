#pragma once
// Internal: splits DBC text into tokens that remember their line and column, so the parser
// can both report "source:line:" and use layout where DBC depends on it (NS_ block, SG_
// receivers end at the end of the line).

#include <string>
#include <string_view>
#include <vector>

namespace ddc::can::detail {

// kError stands for text the lexer could not read (non-strict mode only); `text` holds what
// is wrong, and the parser fails the statement that contains it.
enum class TokenKind { kIdentifier, kNumber, kString, kPunct, kError, kEnd };

struct Token {
  TokenKind kind = TokenKind::kEnd;
  std::string text;  // identifier/number spelling, unescaped string content, or the punct char
  int line = 0;      // 1-based
  int column = 0;    // 0-based, in bytes
  bool first_on_line = false;
  bool starts_with_digit = false;  // an identifier such as "2017_5" (strict DBC: malformed number)

  bool is_punct(char c) const { return kind == TokenKind::kPunct && text.size() == 1 && text[0] == c; }
  bool is_identifier(std::string_view s) const { return kind == TokenKind::kIdentifier && text == s; }
};

/// Tokenizes all of `text`; the last token is kEnd. An unterminated string, a character DBC
/// does not use outside strings, or a number running into letters: with `strict`, throws
/// DbcError ("source:line: ..."); otherwise emits a kError token and goes on. When some quote
/// does not pair up (a string reaches the end of the text), the text is read again with every
/// string that spans lines ended before a line that starts a statement. Digits running into a name ("2017_5", "0_COUNTER") are
/// an identifier with starts_with_digit unless `strict`.
std::vector<Token> tokenize_dbc(std::string_view text, std::string_view source, bool strict);

/// Human-readable spelling of a token for error messages ("'BO_'", "end of file", "string \"x\"").
std::string describe(const Token& token);

}  // namespace ddc::can::detail
