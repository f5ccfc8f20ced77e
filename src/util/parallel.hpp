// One way to run independent jobs on threads, used by every parallel loop of the library.
#pragma once
#include <cstddef>
#include <functional>

namespace transgesture {

// The thread count used when a caller asks for 0 ("automatic"): one per hardware thread
// (at least 1). Negative requests are an Error.
int default_threads(int requested = 0);

// Calls fn(i) for every i in [0, n) on min(threads, n) threads (the caller's among them;
// `threads` = 0 means default_threads()). Indices are handed out in increasing order. The
// first exception any call throws stops the handing out of further indices; calls already
// running finish, then it is rethrown in the caller. Returns after every thread has joined.
void parallel_for(size_t n, int threads, const std::function<void(size_t)>& fn);

}  // namespace transgesture
