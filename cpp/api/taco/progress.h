// taco C++ API: the progress sink that taco::build_dataset reports through.
// Part of the installed headers (include <taco/taco.h>, not this file directly).
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <utility>

#include "rust/cxx.h"

namespace taco {

/// Progress callback of taco::build_dataset: `done` shapes of `total` are finished, the
/// last one being `shape`. Called from taco's worker threads, one call at a time. If it
/// throws, it is not called again; the build still runs to its end (every finished shape
/// is on disk, and a rerun resumes) and build_dataset then throws rust::Error
/// "the progress callback threw: WHAT".
using ProgressCallback = std::function<void(std::size_t done, std::size_t total, const std::string& shape)>;

namespace bridge {

/// Holds the callback for the bridge (an empty callback reports nothing).
class ProgressSink {
 public:
  explicit ProgressSink(ProgressCallback callback) : callback_(std::move(callback)) {}
  void report(std::size_t done, std::size_t total, rust::Str item) const {
    if (callback_) callback_(done, total, std::string(item));
  }

 private:
  ProgressCallback callback_;
};

}  // namespace bridge
}  // namespace taco
