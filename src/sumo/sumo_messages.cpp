#include "sumo/sumo_messages.hpp"

#include <algorithm>
#include <iterator>

#include <fmt/format.h>

#include <sstream>
#include <vector>

namespace intman::sumo_detail {

std::string OneLine(std::string_view text) {
  std::string out;
  for (const char ch : text) {
    if (ch == '\n' || ch == '\r' || ch == '\t' || ch == ' ') {
      if (!out.empty() && out.back() != ' ') out += ' ';
    } else {
      out += ch;
    }
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

std::string SumoLoadFailure(const std::string& printed, const std::string& thrown) {
  std::vector<std::string> errors;
  std::istringstream lines(printed);
  bool in_error = false;
  for (std::string line; std::getline(lines, line);) {
    if (line.starts_with("Error: ")) {
      errors.push_back(line.substr(7));
      in_error = true;
    } else if (in_error && line.starts_with(" ")) {
      const std::string text = OneLine(line);
      if (text.empty() || text == "Possible synonymes:") continue;  // (none)
      errors.back() += "\n" + line;
    } else {
      in_error = false;
    }
  }
  std::erase_if(errors, [](const std::string& e) {
    return e.starts_with("Quitting (on error)") ||
           e.starts_with("Could not parse commandline options");
  });
  constexpr std::string_view kOn = "On processing option '";
  std::string out;
  for (size_t i = 0; i < errors.size(); ++i) {
    std::string e = errors[i];
    if (i + 1 < errors.size() && e.ends_with('.')) e.pop_back();  // joined by "; "
    const size_t cut = e.find("':\n");
    const std::string one =
        e.starts_with(kOn) && cut != std::string::npos
            ? fmt::format("SUMO option {}: {}", e.substr(kOn.size(), cut - kOn.size()),
                          OneLine(std::string_view(e).substr(cut + 3)))
            : "SUMO: " + OneLine(e);
    out += (out.empty() ? "" : "; ") + one;
  }
  if (out.empty()) out = "SUMO: " + OneLine(thrown);
  return out;
}

namespace {

// A warning left out: PREFIX MIDDLE SUFFIX on one line, MIDDLE not empty
// (digits only where `numeric`).
struct DroppedWarning {
  std::string_view prefix, suffix;
  bool numeric;
  bool Matches(std::string_view line) const {
    if (!line.starts_with(prefix) || !line.ends_with(suffix) ||
        line.size() <= prefix.size() + suffix.size())
      return false;
    const std::string_view middle =
        line.substr(prefix.size(), line.size() - prefix.size() - suffix.size());
    return !numeric || middle.find_first_not_of("0123456789") == std::string_view::npos;
  }
};
constexpr DroppedWarning kDropped[] = {
    {"Warning: Suspicious right_before_left junction '", "'.\n", false},
    {"Warning: Vehicle 'r", "' is inserted in emergency situation.\n", true},
};

}  // namespace

void SumoWarningFilter::Put(char ch) {
  if (passing_) {
    out_->sputc(ch);
    if (ch == '\n') passing_ = false;
    return;
  }
  held_ += ch;
  if (ch == '\n') {
    if (std::none_of(std::begin(kDropped), std::end(kDropped),
                     [&](const DroppedWarning& w) { return w.Matches(held_); }))
      out_->sputn(held_.data(), static_cast<std::streamsize>(held_.size()));
    held_.clear();
  } else if (std::none_of(std::begin(kDropped), std::end(kDropped), [&](const DroppedWarning& w) {
               return held_.size() <= w.prefix.size()
                          ? w.prefix.starts_with(held_)
                          : std::string_view(held_).starts_with(w.prefix);
             })) {
    // Cannot become one of the warnings: pass the line on from here.
    out_->sputn(held_.data(), static_cast<std::streamsize>(held_.size()));
    held_.clear();
    passing_ = true;
  }
}

SumoWarningFilter::int_type SumoWarningFilter::overflow(int_type ch) {
  if (traits_type::eq_int_type(ch, traits_type::eof())) return traits_type::not_eof(ch);
  Put(traits_type::to_char_type(ch));
  return ch;
}

std::streamsize SumoWarningFilter::xsputn(const char* s, std::streamsize n) {
  for (std::streamsize i = 0; i < n; ++i) Put(s[i]);
  return n;
}

int SumoWarningFilter::sync() { return out_->pubsync(); }

void SumoWarningFilter::Flush() {
  out_->sputn(held_.data(), static_cast<std::streamsize>(held_.size()));
  held_.clear();
  out_->pubsync();
}

}  // namespace intman::sumo_detail
