// Thread priorities (scheduling.hpp).
#include "colibri/flight/scheduling.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

namespace colibri::flight {

void lower_priority() {
  // Linux: a thread's nice value is its own (raising it needs no privilege); ignored elsewhere.
  ::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 10);
}

bool request_realtime() {
  // SCHED_FIFO needs CAP_SYS_NICE (root, or an rtprio limit): without it the thread stays as it was.
  sched_param sp{};
  sp.sched_priority = 10;
  return ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &sp) == 0;
}

}  // namespace colibri::flight
