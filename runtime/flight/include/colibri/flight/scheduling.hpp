// Thread priorities for the runtime's threads: the control path first, video and vision after.
#pragma once

namespace colibri::flight {

/// Lowers the calling thread's scheduling priority (nice 10): for the threads that decode video and
/// look for the mark, so that the control loop's thread wins the cores when they are scarce.
void lower_priority();
/// Asks real-time (SCHED_FIFO) scheduling for the calling thread: for the navdata receiver and the
/// control loop. Returns false, changing nothing, without the privilege.
bool request_realtime();

}  // namespace colibri::flight
