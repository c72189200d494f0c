// Frames written on a thread of their own while the next views render: a bounded queue in
// front of an io::ImageSink (each file still written whole or not at all, by the sink).
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "fvr/image.h"
#include "fvr/io/sink.h"

namespace fvr::cli {

class FrameWriter {
 public:
  // At most `depth` frames wait at once (the renderer blocks beyond that).
  FrameWriter(const io::ImageSink& sink, std::size_t depth);
  // Writes the frames still waiting (unless a write failed), then stops the thread.
  ~FrameWriter();
  FrameWriter(const FrameWriter&) = delete;
  FrameWriter& operator=(const FrameWriter&) = delete;

  // Queues frame `index`. Rethrows the first failed write's error (nothing more is written).
  void push(std::size_t index, std::vector<Image> channels);
  // Waits until every queued frame is written; rethrows the first failed write's error.
  void finish();

 private:
  void run();
  void rethrow();

  const io::ImageSink& sink_;
  std::size_t depth_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::pair<std::size_t, std::vector<Image>>> queue_;
  bool writing_ = false, stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace fvr::cli
