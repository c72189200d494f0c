// A thread-safe map of shared values that keeps the `capacity` most recently used (internal):
// what the process plans once per size (FFT plans, image transforms) without growing without
// bound when sizes keep changing. A value it drops lives on while a caller holds it.
#pragma once

#include <cstddef>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <utility>

namespace fvr::detail {

template <typename Key, typename Value>
class BoundedCache {
 public:
  explicit BoundedCache(std::size_t capacity) : capacity_(capacity) {}

  // The value of `key`, made by `make()` (returning a shared pointer to it) on first use. make()
  // runs under the cache's lock: values of one cache are made one at a time.
  template <typename Make>
  std::shared_ptr<const Value> get(const Key& key, Make&& make) {
    std::shared_ptr<const Value> dropped;  // released after the lock
    const std::lock_guard lock(mutex_);
    if (auto it = entries_.find(key); it != entries_.end()) {
      order_.splice(order_.begin(), order_, it->second.place);
      return it->second.value;
    }
    std::shared_ptr<const Value> value = std::forward<Make>(make)();
    order_.push_front(key);
    entries_.emplace(key, Entry{value, order_.begin()});
    if (entries_.size() > capacity_) {
      auto last = entries_.find(order_.back());
      dropped = std::move(last->second.value);
      entries_.erase(last);
      order_.pop_back();
    }
    return value;
  }

  std::size_t size() const {
    const std::lock_guard lock(mutex_);
    return entries_.size();
  }
  std::size_t capacity() const { return capacity_; }

 private:
  struct Entry {
    std::shared_ptr<const Value> value;
    typename std::list<Key>::iterator place;
  };
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::list<Key> order_;  // most recently used first
  std::map<Key, Entry> entries_;
};

}  // namespace fvr::detail
