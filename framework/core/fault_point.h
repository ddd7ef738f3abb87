#pragma once
// Named crash points for the crash-consistency tests: with EFFORT_FAULT=NAME in the environment
// the process kills itself (SIGKILL: no destructor, no flush, as a power cut or the OOM killer
// would) when it reaches fault_point("NAME"); EFFORT_FAULT=NAME@N at the N-th time this process
// reaches it. Unset, a fault point costs one getenv.
// The points: checkpoint.before_rename, checkpoint.best_swap, prepare.mid_clips,
// prepare.before_stats, sweep.record_write.
namespace effort {

void fault_point(const char* name);

}  // namespace effort
