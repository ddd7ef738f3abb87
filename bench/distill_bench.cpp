// A distilled student against its teacher, side by side in one process, in alternating rounds:
//   1. the sampler alone, per motion: the teacher's DDIM at --teacher-steps against the student at
//      1, 2 and 4 steps, at batch 1 and 16, plain and naming a region under the effort term (at
//      weight 1, small.yaml's);
//   2. the HTTP round trip of a 120-frame /api/generate through a warm server of each, plain and
//      naming a region;
//   3. 16 clients at once through each warm server: requests per second.
// Prints medians and ratios and the BLAS kernel; records every figure (bench/bench_results.h).
// Usage: distill_bench STUDENT_DIR [--teacher-steps 50] [--frames 120] [--rounds 5] [--student-term 1]
// (--student-term 0: the student's region requests without the term, for one distilled with it)
#include <httplib.h>
#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "bench/bench_main.h"
#include "bench/bench_results.h"
#include "framework/core/log.h"
#include "framework/sampling/run_sampler.h"
#include "services/motion_server.h"

using namespace effort;
using Clock = std::chrono::steady_clock;

namespace {

const char* const kPrompts[] = {"a person waves both hands", "a person walks forward", "a person kicks",
                                "a person bows"};

double seconds(const std::function<void()>& f) {
  const auto t0 = Clock::now();
  f();
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

/// The effort term's weight on a request naming a region: 1 (small.yaml's), or --student-term on
/// the student (0 for one distilled with the term, whose own steps give the control).
int g_student_term = 1;
int term_of(bool student) { return student ? g_student_term : 1; }

std::vector<SampleRequest> requests(const RunSampler& s, int n, int steps, int frames, bool region) {
  std::vector<SampleRequest> out;
  for (int i = 0; i < n; ++i) {
    EffortRequest e;
    e.prompt = kPrompts[i % 4];
    e.frames = frames;
    e.steps = steps;
    e.seed = static_cast<uint64_t>(i);
    if (region) {
      RegionTarget left;
      left.scale = 1.3;
      e.regions.push_back({"left_upper", left});
      e.effort_term = term_of(s.distillation().student());
    }
    out.push_back(resolve_request(e, s.limits(), s.normaliser()));
  }
  return out;
}

std::string body(int i, int steps, int frames, bool region, int term) {
  std::string b = "{\"prompt\": \"" + std::string(kPrompts[i % 4]) + "\", \"frames\": " + std::to_string(frames) +
                  ", \"seed\": " + std::to_string(i) + ", \"steps\": " + std::to_string(steps);
  if (region) b += ", \"effort_term\": " + std::to_string(term) + ", \"regions\": {\"left_upper\": {\"scale\": 1.3}}";
  return b + "}";
}

/// One request's round trip; negative when it failed.
double round_trip(int port, int i, int steps, int frames, bool region, int term = 1) {
  httplib::Client cli("127.0.0.1", port);
  cli.set_read_timeout(600, 0);
  const auto t0 = Clock::now();
  auto r = cli.Post("/api/generate", body(i, steps, frames, region, term), "application/json");
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  return r && r->status == 200 ? s : -1;
}

/// Requests per second with `clients` clients sending back to back.
double throughput(int port, int clients, int total, int steps, int frames) {
  std::atomic<int> next{0}, done{0};
  const auto t0 = Clock::now();
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c)
    threads.emplace_back([&] {
      for (int i = next++; i < total; i = next++)
        if (round_trip(port, i, steps, frames, false) >= 0) ++done;
    });
  for (auto& t : threads) t.join();
  return done / std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  std::map<std::string, int> flags{{"teacher-steps", 50}, {"frames", 120}, {"rounds", 5}, {"student-term", 1}};
  if (!bench::start(argc, argv,
                    "distill_bench STUDENT_DIR [--teacher-steps 50] [--frames 120] [--rounds 5] [--student-term 1]",
                    flags))
    return 2;
  g_student_term = flags["student-term"];
  const int teacher_steps = flags["teacher-steps"], frames = flags["frames"], rounds = flags["rounds"];
  torch::set_num_threads(static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  log::set_level(log::Level::kWarn);
  RunSampler student(argv[1]);
  if (!student.distillation().student()) {
    std::fprintf(stderr, "%s is not a distilled student (effort distill)\n", argv[1]);
    return 2;
  }
  const std::string teacher_dir = student.distillation().teacher;
  RunSampler teacher(teacher_dir);
  const char* core = std::getenv("OPENBLAS_CORETYPE");
  std::printf(
      "student %s, teacher %s: %d frames, %d torch threads, OPENBLAS_CORETYPE=%s, %d rounds (medians); a region "
      "named with the effort term at %d on the student, 1 on the teacher\n",
      argv[1], teacher_dir.c_str(), frames, torch::get_num_threads(), core ? core : "(unset)", rounds, g_student_term);

  // 1. The sampler alone.
  struct Arm {
    std::string name;
    RunSampler* sampler;
    int steps;
  };
  const std::vector<Arm> arms = {{"teacher DDIM " + std::to_string(teacher_steps), &teacher, teacher_steps},
                                 {"student 1 step", &student, 1},
                                 {"student 2 steps", &student, 2},
                                 {"student 4 steps", &student, 4}};
  std::printf("\nthe sampler alone, seconds per motion\n%-18s | %9s %9s | %9s %9s\n", "", "batch 1", "+ region",
              "batch 16", "+ region");
  std::map<std::string, std::vector<double>> t;  // arm|batch|region -> per-motion seconds
  for (const Arm& a : arms) a.sampler->generate_batch(requests(*a.sampler, 2, a.steps, frames, true));  // warm-up
  for (int r = 0; r < rounds; ++r)
    for (const Arm& a : arms)
      for (int batch : {1, 16})
        for (bool region : {false, true}) {
          const auto qs = requests(*a.sampler, batch, a.steps, frames, region);
          t[a.name + "|" + std::to_string(batch) + "|" + std::to_string(region)].push_back(
              seconds([&] { a.sampler->generate_batch(qs); }) / batch);
        }
  auto per = [&](const std::string& arm, int batch, bool region) {
    return median(t[arm + "|" + std::to_string(batch) + "|" + std::to_string(region)]);
  };
  for (const Arm& a : arms) {
    std::printf("%-18s | %8.3fs %8.3fs | %8.3fs %8.3fs\n", a.name.c_str(), per(a.name, 1, false), per(a.name, 1, true),
                per(a.name, 16, false), per(a.name, 16, true));
    for (int batch : {1, 16})
      for (bool region : {false, true})
        bench::record("distill_bench", "sampler alone, seconds per motion", per(a.name, batch, region), "s",
                      {{"arm", a.name},
                       {"batch", batch},
                       {"region", region},
                       {"frames", frames},
                       {"student_term", a.sampler == &student ? g_student_term : 1}});
  }
  const std::string& base = arms[0].name;
  for (int batch : {1, 16}) {
    const double speedup = per(base, batch, false) / per("student 4 steps", batch, false);
    const double term = per("student 4 steps", batch, true) / per("student 4 steps", batch, false);
    std::printf(
        "batch %2d: the teacher / the student at 4 steps x%.1f; a region named (effort term %d) on the student "
        "x%.2f of its plain request\n",
        batch, speedup, g_student_term, term);
    bench::record("distill_bench", "teacher / student at 4 steps, per motion", speedup, "ratio", {{"batch", batch}});
    bench::record("distill_bench", "student at 4 steps, with a region named / plain", term, "ratio",
                  {{"batch", batch}, {"student_term", g_student_term}});
  }

  // 2. and 3. Through warm servers.
  ServeOptions o;
  o.address = "";
  o.http_address = "127.0.0.1:0";
  o.host.max_batch = 16;
  o.host.max_queue_delay_ms = 5;
  o.host.max_inflight = 256;
  MotionServer student_server(argv[1], o), teacher_server(teacher_dir, o);
  round_trip(student_server.http_port(), 0, 4, frames, true, g_student_term);
  round_trip(teacher_server.http_port(), 0, teacher_steps, frames, true);
  std::vector<double> sp, sr, tp, tr;
  for (int r = 0; r < rounds; ++r) {
    sp.push_back(round_trip(student_server.http_port(), r, 4, frames, false));
    tp.push_back(round_trip(teacher_server.http_port(), r, teacher_steps, frames, false));
    sr.push_back(round_trip(student_server.http_port(), r, 4, frames, true, g_student_term));
    tr.push_back(round_trip(teacher_server.http_port(), r, teacher_steps, frames, true));
  }
  std::printf(
      "\nHTTP round trip of a %d-frame /api/generate (medians): student 4 steps %.0f ms (a region named %.0f "
      "ms); teacher DDIM %d %.0f ms (%.0f ms)\n",
      frames, 1000 * median(sp), 1000 * median(sr), teacher_steps, 1000 * median(tp), 1000 * median(tr));
  bench::record("distill_bench", "HTTP round trip, student 4 steps", 1000 * median(sp), "ms", {{"frames", frames}});
  bench::record("distill_bench", "HTTP round trip, student 4 steps, a region named", 1000 * median(sr), "ms",
                {{"frames", frames}, {"student_term", g_student_term}});
  bench::record("distill_bench", "HTTP round trip, teacher", 1000 * median(tp), "ms",
                {{"frames", frames}, {"steps", teacher_steps}});
  bench::record("distill_bench", "HTTP round trip, teacher, a region named", 1000 * median(tr), "ms",
                {{"frames", frames}, {"steps", teacher_steps}});
  const double s16 = throughput(student_server.http_port(), 16, 64, 4, frames);
  const double t16 = throughput(teacher_server.http_port(), 16, 16, teacher_steps, frames);
  std::printf("16 clients: student 4 steps %.1f requests/s, teacher DDIM %d %.2f requests/s (x%.1f)\n", s16,
              teacher_steps, t16, t16 > 0 ? s16 / t16 : 0.0);
  bench::record("distill_bench", "requests/s at 16 clients, student 4 steps", s16, "1/s", {{"frames", frames}});
  bench::record("distill_bench", "requests/s at 16 clients, teacher", t16, "1/s",
                {{"frames", frames}, {"steps", teacher_steps}});
  return 0;
}
