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
#include "tools/effort/request_flags.h"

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
  Args args(argv, with_request_flags(with_connection({"out", "bvh", "gif"})), request_switches(), "client generate");
  const v1::GenerateRequest req = request_to_proto(request_from_args(args));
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
      if (!progress)
        progress = std::make_unique<Progress>("generate", ev.steps() > 0 ? ev.steps() : req.steps(), "steps");
      progress->set(ev.step());
    }
  }
  progress.reset();
  check(stream->Finish(), args);
  if (!got) throw Error(ErrorCode::kIo, args.get("target"), "the server ended the stream without a motion");
  double fps = kEffortFps;
  Joints j = joints_from_proto(result.motion(), SkeletonDef::builtin(), 100000, &fps);
  write_npy(out, to_array(j));
  if (args.has("bvh")) write_bvh(args.get("bvh"), j, SkeletonDef::builtin());
  if (args.has("gif")) write_gif(args.get("gif"), j, SkeletonDef::builtin());
  warn_unknown_words({result.unknown_words().begin(), result.unknown_words().end()}, "--prompt");
  AskedTable asked;
  const EffortTable requested = effort_from_proto(result.requested(), &asked);
  print_requested_and_measured(requested, effort_from_proto(result.measured()), asked);
  log::info("wrote ", out, ": ", j.frames, " frames x ", j.joints, " joints at ", fps, " fps (", result.seconds(),
            " s of compute, batch of ", result.batch_size(), ")");
  return 0;
}

int run_info(const std::vector<std::string>& argv) {
  Args args(argv, kConnection, {}, "client info");
  auto stub = connect(args);
  grpc::ClientContext ctx;
  prepare(args, ctx);
  v1::ModelInfo info;
  check(stub->GetModelInfo(&ctx, v1::GetModelInfoRequest(), &info), args);
  std::printf(
      "model %s, conditioning %s\nframes %d..%d (multiples of %d), steps up to %d (default %d), guidance %.2f, max "
      "batch %d\n",
      info.name().c_str(), info.conditioning().c_str(), info.min_frames(), info.max_frames(), info.frame_multiple(),
      info.max_steps(), info.default_steps(), info.default_guidance(), info.max_batch());
  std::printf("%-14s %12s %12s   (typical effort, 120 frames)\n", "region", "peak", "collective");
  for (const auto& b : info.baseline())
    std::printf("%-14s %12.5f %12.4f\n", b.region().c_str(), b.peak(), b.collective());
  return 0;
}

int run_effort(const std::vector<std::string>& argv) {
  Args args(argv, with_connection({"fps"}), {}, "client effort");
  const std::string path = args.positional_at(0, "a joints .npy file (T x 22 x 3)");
  Joints j = joints_from_array(read_npy(path), path, SkeletonDef::builtin().num_joints());
  v1::ComputeEffortRequest req;
  joints_to_proto(j, args.has("fps") ? parse_double(args.get("fps"), "--fps") : double(kEffortFps),
                  req.mutable_motion());
  auto stub = connect(args);
  grpc::ClientContext ctx;
  prepare(args, ctx);
  v1::ComputeEffortResponse resp;
  check(stub->ComputeEffort(&ctx, req, &resp), args);
  std::printf("%-14s %12s %12s\n", "region", "peak", "collective");
  for (const auto& r : resp.regions())
    std::printf("%-14s %12.5f %12.4f\n", r.region().c_str(), r.peak(), r.collective());
  return 0;
}

}  // namespace
EFFORT_COMMAND("client generate",
               "generate a motion on an `effort serve` server (progress, then the motion and its measured effort)",
               std::string("effort client generate --target HOST:PORT ") + kRequestUsage +
                   "\n       --out J.npy [--bvh M.bvh] [--gif M.gif] [--token-file F] [--tls-ca F] [--timeout S]\n\n"
                   "  The same request flags as `effort sample`; unset numbers take the served run's.",
               run_generate);
EFFORT_COMMAND("client info", "the served model: regions, typical effort, limits",
               "effort client info --target HOST:PORT [--token-file F] [--tls-ca F] [--timeout S]", run_info);
EFFORT_COMMAND("client effort", "effort per region of a joints .npy, computed by the server",
               "effort client effort J.npy --target HOST:PORT [--fps 20] [--token-file F] [--tls-ca F] [--timeout S]",
               run_effort);
}  // namespace effort::cli
