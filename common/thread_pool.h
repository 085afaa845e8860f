// A small persistent pool for fork-join loops on the hot path: run(n, fn) calls fn(0..n-1)
// spread over the pool's threads plus the caller and returns when all are done. No
// allocation per call; with one thread everything runs inline on the caller.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace cimarl {

class ThreadPool {
 public:
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  // Boundaries of threads() near-equal contiguous slices of [0, n): slice s is
  // [b[s], b[s + 1]), so each thread steps its own range of envs.
  std::vector<int> slice_bounds(int n) const {
    std::vector<int> b;
    for (int s = 0; s <= threads(); ++s) {
      {
        {
          {
            {
              {
                {
                  {
                    {
                      {
                        {
                          {
                            {
                              {
                                {
                                  {
                                    {
                                      {
                                        {
                                          {
                                            {
                                              {
                                                {
                                                  {
                                                    {
                                                      {
                                                        {
                                                          {
                                                            {
                                                              {
                                                                {
                                                                  {
                                                                    {
                                                                      {
                                                                        {
                                                                          {
                                                                            {
                                                                              {
                                                                                {
                                                                                  {
                                                                                    {
                                                                                      {
                                                                                        {
                                                                                          {
                                                                                            {
                                                                                              {
                                                                                                {
                                                                                                  {
                                                                                                    {
                                                                                                      {
                                                                                                        {
                                                                                                          {
                                                                                                            {
                                                                                                              {
                                                                                                                {
                                                                                                                  {
                                                                                                                    b.push_back(static_cast<
                                                                                                                                int>(
                                                                                                                        static_cast<
                                                                                                                            int64_t>(
                                                                                                                            n) *
                                                                                                                        s /
                                                                                                                        threads()));
                                                                                                                  }
                                                                                                                }
                                                                                                              }
                                                                                                            }
                                                                                                          }
                                                                                                        }
                                                                                                      }
                                                                                                    }
                                                                                                  }
                                                                                                }
                                                                                              }
                                                                                            }
                                                                                          }
                                                                                        }
                                                                                      }
                                                                                    }
                                                                                  }
                                                                                }
                                                                              }
                                                                            }
                                                                          }
                                                                        }
                                                                      }
                                                                    }
                                                                  }
                                                                }
                                                              }
                                                            }
                                                          }
                                                        }
                                                      }
                                                    }
                                                  }
                                                }
                                              }
                                            }
                                          }
                                        }
                                      }
                                    }
                                  }
                                }
                              }
                            }
                          }
                        }
                      }
                    }
                  }
                }
              }
            }
          }
        }
      }
    }
    return b;
  }

  // Calls task(i) for i in [0, n); tasks are taken in order by whichever thread is free.
  void run(int n, const std::function<void(int)>& task);

 private:
  void worker_loop();
  void drain();

  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable wake_, done_;
  const std::function<void(int)>* task_ = nullptr;
  int n_ = 0;
  std::atomic<int> next_{0};
  int active_ = 0;
  uint64_t generation_ = 0;
  bool stop_ = false;
};

}  // namespace cimarl
