#pragma once
// Internal: splits DBC text into tokens that remember their line and column, so the parser
// can both report "source:line:" and use layout where DBC depends on it (NS_ block, SG_
// receivers end at the end of the line).

#include <string>
#include <string_view>
#include <vector>

namespace ddc::can::detail {

enum class TokenKind { kIdentifier, kNumber, kString, kPunct, kEnd };

struct Token {
  TokenKind kind = TokenKind::kEnd;
  std::string text;  // identifier/number spelling, unescaped string content, or the punct char
  int line = 0;      // 1-based
  int column = 0;    // 0-based, in bytes
  bool first_on_line = false;

  bool is_punct(char c) const { return kind == TokenKind::kPunct && text.size() == 1 && text[0] == c; }
  bool is_identifier(std::string_view s) const { return kind == TokenKind::kIdentifier && text == s; }
};

/// Tokenizes all of `text`; the last token is kEnd. Throws DbcError ("source:line: ...") for an
/// unterminated string or a character DBC does not use outside strings.
std::vector<Token> tokenize_dbc(std::string_view text, std::string_view source);

/// Human-readable spelling of a token for error messages ("'BO_'", "end of file", "string \"x\"").
std::string describe(const Token& token);

}  // namespace ddc::can::detail
