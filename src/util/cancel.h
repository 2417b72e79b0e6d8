// A cancel token: a shared flag a long job polls between steps. Copies share
// the flag, so the caller keeps one copy and the job another. Cancel() only
// stores to a lock-free atomic, so it may be called from a signal handler.
#pragma once

#include <atomic>
#include <memory>

namespace plcr {

class CancelToken {
 public:
  CancelToken() : flag_(std::make_shared<std::atomic<bool>>(false)) {}
  void Cancel() const { flag_->store(true, std::memory_order_relaxed); }
  bool cancelled() const { return flag_->load(std::memory_order_relaxed); }
  // The flag itself, for a signal handler that may not copy a shared_ptr.
  std::atomic<bool>* flag() const { return flag_.get(); }

 private:
  std::shared_ptr<std::atomic<bool>> flag_;
};
static_assert(std::atomic<bool>::is_always_lock_free, "CancelToken::Cancel must be async-signal-safe");

}  // namespace plcr
