#include "frame_writer.h"

namespace fvr::cli {

FrameWriter::FrameWriter(const io::ImageSink& sink, std::size_t depth)
    : sink_(sink), depth_(depth > 0 ? depth : 1), thread_([this] { run(); }) {}

FrameWriter::~FrameWriter() {
  {
    // The frames rendered before a failure elsewhere are still written (each whole)
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return (queue_.empty() && !writing_) || error_; });
    stop_ = true;
    queue_.clear();
  }
  changed_.notify_all();
  thread_.join();
}

void FrameWriter::rethrow() {
  if (error_) std::rethrow_exception(error_);
}

void FrameWriter::push(std::size_t index, std::vector<Image> channels) {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return queue_.size() < depth_ || error_; });
  rethrow();
  queue_.emplace_back(index, std::move(channels));
  changed_.notify_all();
}

void FrameWriter::finish() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return (queue_.empty() && !writing_) || error_; });
  rethrow();
}

void FrameWriter::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return stop_ || !queue_.empty(); });
    if (stop_) return;
    auto frame = std::move(queue_.front());
    queue_.pop_front();
    writing_ = true;
    changed_.notify_all();  // a slot is free
    lock.unlock();
    std::exception_ptr failed;
    try {
      sink_.write(frame.first, std::move(frame.second));
    } catch (...) {
      failed = std::current_exception();
    }
    lock.lock();
    writing_ = false;
    if (failed && !error_) {
      error_ = failed;
      queue_.clear();
    }
    changed_.notify_all();
  }
}

}  // namespace fvr::cli
