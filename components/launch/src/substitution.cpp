#include "ddc/launch/substitution.hpp"

#include <stdexcept>
#include <string>
#include <vector>

namespace ddc::launch {

namespace {

/// Recursive-descent expansion. `pos` walks `text`; a substitution's arguments may contain
/// further substitutions, which are expanded before the outer one is evaluated.
class Expander {
 public:
  Expander(std::string_view text, const SubstitutionContext& context) : text_(text), context_(context) {}

  std::string run() { return expand_until(/*inside=*/false); }

 private:
  // Expands plain text and substitutions up to the end (top level) or up to the ')' closing
  // the current substitution (inside), which it consumes.
  std::string expand_until(bool inside) {
    std::string out;
    while (pos_ < text_.size()) {
      if (text_.compare(pos_, 2, "$(") == 0) {
        pos_ += 2;
        out += evaluate();
      } else if (inside && text_[pos_] == ')') {
        return out;
      } else {
        out += text_[pos_++];
      }
    }
    if (inside) throw std::invalid_argument("unterminated '$(' in '" + std::string(text_) + "'");
    return out;
  }

  // After "$(": reads the words of one substitution and its closing ')', returns its value.
  std::string evaluate() {
    const std::size_t start = pos_ - 2;
    std::vector<std::string> words;
    for (;;) {
      while (pos_ < text_.size() && (text_[pos_] == ' ' || text_[pos_] == '\t')) ++pos_;
      if (pos_ >= text_.size()) {
        throw std::invalid_argument("unterminated '$(' in '" + std::string(text_) + "'");
      }
      if (text_[pos_] == ')') {
        ++pos_;
        break;
      }
      words.push_back(read_word());
    }
    const std::string whole(text_.substr(start, pos_ - start));
    if (words.empty()) throw std::invalid_argument("empty substitution '$()'");
    const std::string& kind = words[0];
    if (kind == "var") {
      if (words.size() != 2) throw std::invalid_argument("'" + whole + "': var takes one name");
      if (context_.variables != nullptr) {
        const auto it = context_.variables->find(words[1]);
        if (it != context_.variables->end()) return it->second;
      }
      throw std::invalid_argument("undefined launch configuration '" + words[1] + "' in '" + whole + "'");
    }
    if (kind == "env") {
      if (words.size() != 2 && words.size() != 3) {
        throw std::invalid_argument("'" + whole + "': env takes a name and an optional default");
      }
      if (context_.environment != nullptr) {
        const auto it = context_.environment->find(words[1]);
        if (it != context_.environment->end()) return it->second;
      }
      if (words.size() == 3) return words[2];
      throw std::invalid_argument("environment variable '" + words[1] + "' is not set in '" + whole +
                                  "' (give a default: $(env " + words[1] + " DEFAULT))");
    }
    if (kind == "dirname") {
      if (words.size() != 1) throw std::invalid_argument("'" + whole + "': dirname takes no argument");
      return context_.dirname;
    }
    throw std::invalid_argument("unknown substitution '" + kind + "' in '" + whole +
                                "' (supported: var, env, dirname)");
  }

  // One word: characters up to a blank or ')', with nested substitutions expanded and
  // single-quoted spans taken literally.
  std::string read_word() {
    std::string word;
    while (pos_ < text_.size() && text_[pos_] != ' ' && text_[pos_] != '\t' && text_[pos_] != ')') {
      if (text_.compare(pos_, 2, "$(") == 0) {
        pos_ += 2;
        word += evaluate();
      } else if (text_[pos_] == '\'') {
        const std::size_t close = text_.find('\'', pos_ + 1);
        if (close == std::string_view::npos) {
          throw std::invalid_argument("unterminated quote in '" + std::string(text_) + "'");
        }
        word += text_.substr(pos_ + 1, close - pos_ - 1);
        pos_ = close + 1;
      } else {
        word += text_[pos_++];
      }
    }
    return word;
  }

  std::string_view text_;
  const SubstitutionContext& context_;
  std::size_t pos_ = 0;
};

}  // namespace

std::string substitute(std::string_view text, const SubstitutionContext& context) {
  if (text.find("$(") == std::string_view::npos) return std::string(text);
  return Expander(text, context).run();
}

}  // namespace ddc::launch
