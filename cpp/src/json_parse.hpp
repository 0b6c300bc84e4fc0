#pragma once
// JSON parsing with a nesting bound (internal): nlohmann parses iteratively, but copying or
// walking a value 300 000 levels deep recurses; documents nested beyond kMaxJsonDepth are
// refused while they are parsed, before any such value exists.
#include <nlohmann/json.hpp>

#include <stdexcept>
#include <string>

#include "rfppo/file_io.hpp"

namespace rfppo::detail {

/// `text` parsed; std::invalid_argument "<what> is not valid JSON: ..." or "... nests deeper than N".
template <class Iterator>
nlohmann::json parseJson(Iterator first, Iterator last, const std::string& what) {
  bool too_deep = false;
  const nlohmann::json::parser_callback_t limit = [&too_deep](int depth, nlohmann::json::parse_event_t,
                                                              nlohmann::json&) {
    if (depth > kMaxJsonDepth) too_deep = true;
    return !too_deep;  // (discarding stops the value growing; the parse is then abandoned below)
  };
  try {
    nlohmann::json j = nlohmann::json::parse(first, last, limit);
    if (too_deep) throw std::invalid_argument("");
    return j;
  } catch (const nlohmann::json::exception& e) {
    if (!too_deep) throw std::invalid_argument(what + " is not valid JSON: " + e.what());
  } catch (const std::invalid_argument&) {
  }
  throw std::invalid_argument(what + " nests deeper than " + std::to_string(kMaxJsonDepth) + " levels");
}

inline nlohmann::json parseJson(const std::string& text, const std::string& what) {
  return parseJson(text.begin(), text.end(), what);
}

}  // namespace rfppo::detail
