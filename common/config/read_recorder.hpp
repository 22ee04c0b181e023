// What a configuration parse read, key by key: for the check that a shipped file of defaults
// says what the code does (a default changed in one place and not in the other is named).
#pragma once

#include <string>
#include <vector>

namespace sprayd::config {

/// While one is alive on a thread, every key a TableReader of that thread takes from a file is
/// noted with the value its field held before (the built-in default, when the parse starts
/// from one) and the value read, as exact text: so a test can check that a shipped file of
/// defaults says what the code does.
struct KeyRead {
    std::string key, before, after;
};
class ReadRecorder {
  public:
    ReadRecorder();
    ~ReadRecorder();
    ReadRecorder(const ReadRecorder&) = delete;
    ReadRecorder& operator=(const ReadRecorder&) = delete;
    const std::vector<KeyRead>& reads() const { return reads_; }

  private:
    std::vector<KeyRead> reads_;
    ReadRecorder* outer_;
};

}  // namespace sprayd::config
