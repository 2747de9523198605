#include "backends/sumo_messages.hpp"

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

constexpr std::string_view kWarning = "Warning: Suspicious right_before_left junction '";

}  // namespace

void RightBeforeLeftWarningFilter::Put(char ch) {
  if (passing_) {
    out_->sputc(ch);
    if (ch == '\n') passing_ = false;
    return;
  }
  held_ += ch;
  if (ch == '\n') {
    if (!(held_.starts_with(kWarning) && held_.ends_with("'.\n")))
      out_->sputn(held_.data(), static_cast<std::streamsize>(held_.size()));
    held_.clear();
  } else if (held_.size() <= kWarning.size() && !kWarning.starts_with(held_)) {
    // Cannot become the warning: pass the line on from here.
    out_->sputn(held_.data(), static_cast<std::streamsize>(held_.size()));
    held_.clear();
    passing_ = true;
  }
}

RightBeforeLeftWarningFilter::int_type RightBeforeLeftWarningFilter::overflow(int_type ch) {
  if (traits_type::eq_int_type(ch, traits_type::eof())) return traits_type::not_eof(ch);
  Put(traits_type::to_char_type(ch));
  return ch;
}

std::streamsize RightBeforeLeftWarningFilter::xsputn(const char* s, std::streamsize n) {
  for (std::streamsize i = 0; i < n; ++i) Put(s[i]);
  return n;
}

int RightBeforeLeftWarningFilter::sync() { return out_->pubsync(); }

void RightBeforeLeftWarningFilter::Flush() {
  out_->sputn(held_.data(), static_cast<std::streamsize>(held_.size()));
  held_.clear();
  out_->pubsync();
}

}  // namespace intman::sumo_detail
