// effort client generate|info|effort: the gRPC client of `effort serve`.
#include <grpcpp/grpcpp.h>

#include <cstdio>

#include "effort/v1/motion.grpc.pb.h"
#include "framework/core/error.h"
#include "framework/core/log.h"
#include "framework/core/progress.h"
#include "framework/core/strings.h"
#include "framework/motion/bvh_export.h"
#include "framework/motion/gif_render.h"
#include "framework/motion/npy.h"
#include "framework/motion/skeleton.h"
#include "services/proto_convert.h"
#include "tools/effort/command.h"
#include "tools/effort/region_flags.h"

namespace effort::cli {
namespace {

const std::set<std::string> kConnection{"target", "token-file", "tls-ca", "timeout"};

std::set<std::string> with_connection(std::set<std::string> flags) {
  flags.insert(kConnection.begin(), kConnection.end());
  return flags;
}

/// A stub for --target, with TLS if --tls-ca is given.
std::unique_ptr<v1::MotionService::Stub> connect(const Args& args) {
  std::shared_ptr<grpc::ChannelCredentials> creds = grpc::InsecureChannelCredentials();
  if (args.has("tls-ca")) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = read_file(args.get("tls-ca"));
    creds = grpc::SslCredentials(ssl);
  }
  grpc::ChannelArguments ch;
  ch.SetMaxReceiveMessageSize(64 << 20);
  return v1::MotionService::NewStub(grpc::CreateCustomChannel(args.get("target", "127.0.0.1:50051"), creds, ch));
}

void prepare(const Args& args, grpc::ClientContext& ctx) {
  if (args.has("token-file")) ctx.AddMetadata("authorization", "Bearer " + trim(read_file(args.get("token-file"))));
  const double timeout = args.has("timeout") ? parse_double(args.get("timeout"), "--timeout") : 600;
  if (!(timeout > 0)) throw Error(ErrorCode::kInvalidArgument, "--timeout", "must be > 0 seconds");
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(static_cast<long>(timeout * 1000)));
}

void check(const grpc::Status& st, const Args& args) {
  if (!st.ok()) throw Error(error_code_of(st.error_code()), args.get("target", "127.0.0.1:50051"), st.error_message());
}

int run_generate(const std::vector<std::string>& argv) {
  Args args(argv, with_connection({"prompt", "frames", "seed", "steps", "guidance", "effort-guidance", "effort-term", "scale", "region", "out", "bvh", "gif"}),
            {"allow-extrapolation"}, "client generate");
  v1::GenerateRequest req;
  req.set_prompt(args.require("prompt"));
  req.set_frames(static_cast<int>(parse_long(args.get("frames", "0"), "--frames")));
  req.set_seed(static_cast<uint64_t>(parse_long(args.get("seed", "0"), "--seed")));
  req.set_steps(static_cast<int>(parse_long(args.get("steps", "0"), "--steps")));
  if (args.has("guidance")) req.set_guidance(static_cast<float>(parse_double(args.get("guidance"), "--guidance")));
  if (args.has("effort-guidance")) req.set_effort_guidance(static_cast<float>(parse_double(args.get("effort-guidance"), "--effort-guidance")));
  if (args.has("effort-term")) req.set_effort_term(static_cast<float>(parse_double(args.get("effort-term"), "--effort-term")));
  if (args.has("scale")) req.set_scale(static_cast<float>(parse_double(args.get("scale"), "--scale")));
  req.set_allow_extrapolation(args.has("allow-extrapolation"));
  for (const auto& spec : args.all("region")) {
    auto [name, t] = parse_region(spec);
    v1::RegionTarget& target = (*req.mutable_regions())[name];
    if (t.scale) {
      target.set_scale(static_cast<float>(*t.scale));
    } else {
      if ((t.peak && *t.peak == 0) || (t.collective && *t.collective == 0))
        throw Error(ErrorCode::kInvalidArgument, "--region " + name,
                    "an absolute 0 reads as unset over gRPC; hold the region still with " + name + "=0");
      target.mutable_absolute()->set_region(name);
      if (t.peak) target.mutable_absolute()->set_peak(static_cast<float>(*t.peak));
      if (t.collective) target.mutable_absolute()->set_collective(static_cast<float>(*t.collective));
    }
  }
  const std::string out = args.require("out");
  auto stub = connect(args);
  grpc::ClientContext ctx;
  prepare(args, ctx);
  auto stream = stub->GenerateStream(&ctx, req);
  v1::GenerateEvent ev;
  v1::GenerateResponse result;
  bool got = false;
  std::unique_ptr<Progress> progress;
  while (stream->Read(&ev)) {
    if (ev.has_result()) {
      result = ev.result();
      got = true;
    } else {
      // The server says how many steps the request resolved to (its default where --steps was not given).
      if (!progress) progress = std::make_unique<Progress>("generate", ev.steps() > 0 ? ev.steps() : req.steps(), "steps");
      progress->set(ev.step());
    }
  }
  progress.reset();
  check(stream->Finish(), args);
  if (!got) throw Error(ErrorCode::kIo, args.get("target"), "the server ended the stream without a motion");
  double fps = 20;
  Joints j = joints_from_proto(result.motion(), 100000, &fps);
  write_npy(out, to_array(j));
  if (args.has("bvh")) write_bvh(args.get("bvh"), j, SkeletonDef::builtin());
  if (args.has("gif")) write_gif(args.get("gif"), j, SkeletonDef::builtin());
  std::vector<Asked> asked;
  const EffortTable requested = effort_from_proto(result.requested(), &asked);
  print_requested_and_measured(requested, effort_from_proto(result.measured()), asked);
  log::info("wrote ", out, ": ", j.frames, " frames x 22 joints at 20 fps (", result.seconds(), " s of compute, batch of ", result.batch_size(), ")");
  return 0;
}

int run_info(const std::vector<std::string>& argv) {
  Args args(argv, kConnection, {}, "client info");
  auto stub = connect(args);
  grpc::ClientContext ctx;
  prepare(args, ctx);
  v1::ModelInfo info;
  check(stub->GetModelInfo(&ctx, v1::GetModelInfoRequest(), &info), args);
  std::printf("model %s, conditioning %s\nframes %d..%d (multiples of %d), steps up to %d (default %d), guidance %.2f, max batch %d\n",
              info.name().c_str(), info.conditioning().c_str(), info.min_frames(), info.max_frames(), info.frame_multiple(), info.max_steps(),
              info.default_steps(), info.default_guidance(), info.max_batch());
  std::printf("%-14s %12s %12s   (typical effort, 120 frames)\n", "region", "peak", "collective");
  for (const auto& b : info.baseline()) std::printf("%-14s %12.5f %12.4f\n", b.region().c_str(), b.peak(), b.collective());
  return 0;
}

int run_effort(const std::vector<std::string>& argv) {
  Args args(argv, with_connection({"fps"}), {}, "client effort");
  const std::string path = args.positional_at(0, "a joints .npy file (T x 22 x 3)");
  Joints j = joints_from_array(read_npy(path), path, 22);
  v1::ComputeEffortRequest req;
  joints_to_proto(j, args.has("fps") ? parse_double(args.get("fps"), "--fps") : 20.0, req.mutable_motion());
  auto stub = connect(args);
  grpc::ClientContext ctx;
  prepare(args, ctx);
  v1::ComputeEffortResponse resp;
  check(stub->ComputeEffort(&ctx, req, &resp), args);
  std::printf("%-14s %12s %12s\n", "region", "peak", "collective");
  for (const auto& r : resp.regions()) std::printf("%-14s %12.5f %12.4f\n", r.region().c_str(), r.peak(), r.collective());
  return 0;
}

}  // namespace
EFFORT_COMMAND("client generate", "generate a motion on an `effort serve` server (progress, then the motion and its measured effort)",
               "effort client generate --target HOST:PORT --prompt TEXT [--frames 120] [--seed 0] [--steps N] [--guidance W] [--effort-guidance W] [--effort-term W]\n"
               "       [--scale S] [--region R=0|S|peak:P,collective:C ...] [--allow-extrapolation] --out J.npy [--bvh M.bvh] [--gif M.gif]\n"
               "       [--token-file F] [--tls-ca F] [--timeout S]",
               run_generate);
EFFORT_COMMAND("client info", "the served model: regions, typical effort, limits",
               "effort client info --target HOST:PORT [--token-file F] [--tls-ca F] [--timeout S]", run_info);
EFFORT_COMMAND("client effort", "effort per region of a joints .npy, computed by the server",
               "effort client effort J.npy --target HOST:PORT [--fps 20] [--token-file F] [--tls-ca F] [--timeout S]", run_effort);
}  // namespace effort::cli
