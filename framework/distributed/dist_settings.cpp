#include "framework/distributed/dist_settings.h"

#include <cstdlib>

#include "framework/core/error.h"
#include "framework/core/schema.h"
#include "framework/core/strings.h"

namespace effort {
namespace {

Field distributed_section() {
  Schema s;
  s.integer("nproc", 1, 1, 1024, "ranks `effort train` starts on this machine")
      .integer("nnodes", 1, 1, 4096, "machines taking part (each runs the same command)")
      .integer("node_rank", 0, 0, 4095, "this machine's index among nnodes")
      .string("master", "",
              "HOST:PORT of the rendezvous (TCPStore on rank 0); empty: 127.0.0.1 and a free port on one machine")
      .string("store", "tcp", "rendezvous store", {"tcp", "file"})
      .string("store_file", "", "FileStore path (store: file); one machine or a shared filesystem")
      .number("timeout_s", 60, 1, 86400, "a rank silent this long ends the job with an error naming it")
      .number("bucket_mb", 25, 0.01, 4096, "gradient all-reduce bucket size (MiB)");
  Field f{"distributed", FieldType::kMap, "data-parallel training over Gloo"};
  f.sub = std::make_shared<Schema>(s);
  return f;
}

int parse_count(const std::string& text, const std::string& what, int min, int max) {
  long v = parse_long(text, what);
  if (v < min || v > max)
    throw Error(
        ErrorCode::kInvalidArgument, what,
        std::to_string(v) + " is outside the allowed range [" + std::to_string(min) + ", " + std::to_string(max) + "]");
  return static_cast<int>(v);
}

}  // namespace

EFFORT_EXPERIMENT_SECTION(distributed_section());

std::pair<std::string, int> parse_host_port(const std::string& text, const std::string& what) {
  auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0)
    throw Error(ErrorCode::kInvalidArgument, what, "'" + text + "' is not HOST:PORT");
  std::string host = text.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  return {host, parse_count(text.substr(colon + 1), what + " (port)", 1, 65535)};
}

void DistSettings::validate() const {
  if (rank < 0 || rank >= world_size)
    throw Error(ErrorCode::kInvalidArgument, "RANK",
                std::to_string(rank) + " is outside [0, WORLD_SIZE=" + std::to_string(world_size) + ")");
  if (local_rank < 0 || local_rank >= local_world_size)
    throw Error(
        ErrorCode::kInvalidArgument, "LOCAL_RANK",
        std::to_string(local_rank) + " is outside [0, LOCAL_WORLD_SIZE=" + std::to_string(local_world_size) + ")");
  if (node_rank >= nnodes)
    throw Error(ErrorCode::kInvalidArgument, "--node-rank",
                std::to_string(node_rank) + " must be below --nnodes " + std::to_string(nnodes));
  if (store == "file" && store_file.empty() && distributed())
    throw Error(ErrorCode::kInvalidArgument, "--store-file",
                "store 'file' needs a path (distributed.store_file or --store-file)");
  if (store != "tcp" && store != "file")
    throw Error(ErrorCode::kInvalidArgument, "--store", "'" + store + "' is not tcp or file");
  if (nnodes > 1 && store == "tcp" && master_port == 0)
    throw Error(ErrorCode::kInvalidArgument, "--master",
                "training on several machines needs --master HOST:PORT (rank 0's machine)");
  if (store == "file" && nnodes > 1 && store_file.empty())
    throw Error(ErrorCode::kInvalidArgument, "--store-file",
                "a FileStore across machines needs a path on a shared filesystem");
}

std::string first_slurm_host(const std::string& list) {
  // "node[1-2,5],gpu7" -> "node1": the first name, its first bracketed number kept as written.
  std::string first;
  int depth = 0;
  for (char c : list) {
    if (c == ',' && depth == 0) break;
    depth += c == '[' ? 1 : c == ']' ? -1 : 0;
    first += c;
  }
  const size_t open = first.find('[');
  if (open == std::string::npos) return first;
  const size_t close = first.find(']', open);
  std::string inside = first.substr(open + 1, close == std::string::npos ? std::string::npos : close - open - 1);
  inside = inside.substr(0, inside.find_first_of(",-"));
  return first.substr(0, open) + inside + (close == std::string::npos ? "" : first_slurm_host(first.substr(close + 1)));
}

int slurm_tasks_on_node(const std::string& tasks_per_node, int node) {
  // "2(x3),1": two tasks on each of the first three nodes, then one.
  int seen = 0;
  for (const std::string& part : split(tasks_per_node, ',')) {
    const size_t x = part.find("(x");
    const int tasks = static_cast<int>(parse_count(part.substr(0, x), "SLURM_STEP_TASKS_PER_NODE", 1, 1 << 20));
    const int nodes = x == std::string::npos ? 1
                                             : static_cast<int>(parse_count(part.substr(x + 2, part.size() - x - 3),
                                                                            "SLURM_STEP_TASKS_PER_NODE", 1, 1 << 20));
    if (node < seen + nodes) return tasks;
    seen += nodes;
  }
  throw Error(
      ErrorCode::kInvalidArgument, "SLURM_STEP_TASKS_PER_NODE",
      "'" + tasks_per_node + "' names " + std::to_string(seen) + " node(s), this is node " + std::to_string(node));
}

DistSettings resolve_dist_settings(const Config& cfg, const std::map<std::string, std::string>& env,
                                   const std::map<std::string, std::string>& flags) {
  DistSettings d;
  auto conf = [&](const std::string& key) { return cfg.at("distributed." + key); };
  d.nproc = conf("nproc").as<int>();
  d.nnodes = conf("nnodes").as<int>();
  d.node_rank = conf("node_rank").as<int>();
  d.store = conf("store").as<std::string>();
  d.store_file = conf("store_file").as<std::string>();
  d.timeout_s = conf("timeout_s").as<double>();
  d.bucket_mb = conf("bucket_mb").as<double>();
  std::string master = conf("master").as<std::string>();
  if (!master.empty())
    std::tie(d.master_addr, d.master_port) = parse_host_port(master, cfg.where("distributed.master"));

  auto has = [](const std::map<std::string, std::string>& m, const std::string& k) {
    return m.count(k) && !m.at(k).empty();
  };
  if (has(env, "MASTER_ADDR")) d.master_addr = env.at("MASTER_ADDR");
  if (has(env, "EFFORT_STORE_PORT_FILE")) d.store_port_file = env.at("EFFORT_STORE_PORT_FILE");
  // Port 0 only where our launcher waits for rank 0 to say which port the OS gave its store.
  if (has(env, "MASTER_PORT"))
    d.master_port = parse_count(env.at("MASTER_PORT"), "MASTER_PORT", d.store_port_file.empty() ? 1 : 0, 65535);
  if (has(env, "EFFORT_STORE")) d.store = env.at("EFFORT_STORE");
  if (has(env, "EFFORT_STORE_FILE")) d.store_file = env.at("EFFORT_STORE_FILE");
  std::map<std::string, std::string> ranks = env;
  // A task of a Slurm job step (srun) is a rank by Slurm's own variables, where no launcher set
  // torchrun's: the batch script itself (no step) is not.
  if (!has(env, "RANK") && has(env, "SLURM_STEP_ID") && has(env, "SLURM_PROCID") && has(env, "SLURM_STEP_NUM_TASKS")) {
    ranks["RANK"] = env.at("SLURM_PROCID");
    ranks["WORLD_SIZE"] = env.at("SLURM_STEP_NUM_TASKS");
    if (has(env, "SLURM_LOCALID")) ranks["LOCAL_RANK"] = env.at("SLURM_LOCALID");
    if (has(env, "SLURM_STEP_TASKS_PER_NODE"))
      ranks["LOCAL_WORLD_SIZE"] = std::to_string(slurm_tasks_on_node(
          env.at("SLURM_STEP_TASKS_PER_NODE"),
          has(env, "SLURM_NODEID") ? parse_count(env.at("SLURM_NODEID"), "SLURM_NODEID", 0, 1 << 20) : 0));
    if (!has(env, "MASTER_ADDR") && has(env, "SLURM_STEP_NODELIST"))
      d.master_addr = first_slurm_host(env.at("SLURM_STEP_NODELIST"));
    if (!has(env, "MASTER_PORT") && has(env, "SLURM_JOB_ID"))
      d.master_port = 20000 + static_cast<int>(parse_count(env.at("SLURM_JOB_ID"), "SLURM_JOB_ID", 0, 1 << 30) % 10000);
  }
  if (has(ranks, "RANK")) {
    const auto& env = ranks;
    d.rank_process = true;
    if (!has(env, "WORLD_SIZE"))
      throw Error(ErrorCode::kInvalidArgument, "WORLD_SIZE", "RANK is set but WORLD_SIZE is not");
    d.world_size = parse_count(env.at("WORLD_SIZE"), "WORLD_SIZE", 1, 1 << 20);
    d.rank = parse_count(env.at("RANK"), "RANK", 0, (1 << 20) - 1);
    d.local_world_size =
        has(env, "LOCAL_WORLD_SIZE") ? parse_count(env.at("LOCAL_WORLD_SIZE"), "LOCAL_WORLD_SIZE", 1, 1 << 20) : 1;
    d.local_rank = has(env, "LOCAL_RANK") ? parse_count(env.at("LOCAL_RANK"), "LOCAL_RANK", 0, (1 << 20) - 1) : 0;
    if (d.world_size > 1 && d.store == "tcp" && d.master_port == 0 && !(d.rank == 0 && !d.store_port_file.empty()))
      throw Error(ErrorCode::kInvalidArgument, "MASTER_PORT",
                  "RANK and WORLD_SIZE are set but MASTER_PORT is not (or use --store file)");
  }

  if (has(flags, "nproc")) d.nproc = parse_count(flags.at("nproc"), "--nproc", 1, 1024);
  if (has(flags, "nnodes")) d.nnodes = parse_count(flags.at("nnodes"), "--nnodes", 1, 4096);
  if (has(flags, "node-rank")) d.node_rank = parse_count(flags.at("node-rank"), "--node-rank", 0, 4095);
  if (has(flags, "master")) std::tie(d.master_addr, d.master_port) = parse_host_port(flags.at("master"), "--master");
  if (has(flags, "store")) d.store = flags.at("store");
  if (has(flags, "store-file")) d.store_file = flags.at("store-file");
  if (has(flags, "dist-timeout")) {
    d.timeout_s = parse_double(flags.at("dist-timeout"), "--dist-timeout");
    if (!(d.timeout_s >= 1 && d.timeout_s <= 86400))
      throw Error(ErrorCode::kInvalidArgument, "--dist-timeout",
                  flags.at("dist-timeout") + " s is outside the allowed range [1, 86400]");
  }
  d.validate();
  return d;
}

}  // namespace effort
