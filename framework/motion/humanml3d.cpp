#include "framework/motion/humanml3d.h"

#include <algorithm>
#include <cmath>

#include "framework/core/error.h"

namespace effort::hml {

namespace {

const Vec3 kUp{0, 1, 0};
const Vec3 kForward{0, 0, 1};

// qbetween that stays finite for opposite or degenerate vectors (numpy would give NaN).
Quat safe_between(const Vec3& u, const Vec3& v) {
  Vec3 c = cross(u, v);
  double w = std::sqrt(dot(u, u) * dot(v, v)) + dot(u, v);
  if (w * w + dot(c, c) < 1e-20) {
    if (dot(v, v) < 1e-20 || dot(u, u) < 1e-20) return Quat{};
    Vec3 axis = std::fabs(u.x) < 0.9 ? cross(u, {1, 0, 0}) : cross(u, {0, 1, 0});
    return axis_angle(axis, M_PI);
  }
  return between(u, v);
}

Vec3 unit_or(const Vec3& v, const Vec3& fallback) {
  double n = norm(v);
  return n > 1e-12 ? v * (1.0 / n) : fallback;
}

}  // namespace

std::vector<Vec3> gaussian_filter(const std::vector<Vec3>& x, double sigma) {
  const int radius = static_cast<int>(4.0 * sigma + 0.5);
  std::vector<double> w(2 * radius + 1);
  double sum = 0;
  for (int k = -radius; k <= radius; ++k) sum += w[k + radius] = std::exp(-0.5 * k * k / (sigma * sigma));
  for (auto& v : w) v /= sum;
  const int n = static_cast<int>(x.size());
  std::vector<Vec3> out(n);
  for (int t = 0; t < n; ++t) {
    Vec3 acc;
    for (int k = -radius; k <= radius; ++k) acc += x[std::clamp(t + k, 0, n - 1)] * w[k + radius];
    out[t] = acc;
  }
  return out;
}

std::vector<Quat> inverse_kinematics(const Joints& pos, const SkeletonDef& sk, bool smooth_forward) {
  const int T = pos.frames, J = pos.joints;
  // The official code unpacks face_joint_indx [r_hip, l_hip, r_sdr, l_sdr] as (l_hip, r_hip, ...),
  // so its hip term points the opposite way to the shoulder term. We keep that quirk: it decides
  // the root rotation and so every published feature.
  const int f0 = sk.face[0], f1 = sk.face[1], f2 = sk.face[2], f3 = sk.face[3];
  std::vector<Vec3> forward(T);
  for (int t = 0; t < T; ++t) {
    Vec3 across = (pos.at(t, f1) - pos.at(t, f0)) + (pos.at(t, f2) - pos.at(t, f3));
    across = unit_or(across, {1, 0, 0});
    forward[t] = cross(kUp, across);
  }
  if (smooth_forward) forward = gaussian_filter(forward, 20);
  std::vector<Quat> q(static_cast<size_t>(T) * J);
  for (int t = 0; t < T; ++t) {
    Vec3 f = unit_or(forward[t], kForward);
    // The published HumanML3D features were made with the first frame's root rotation forced to
    // identity (the line is active in the release that produced them); frame 0 is already facing
    // +Z after canonicalisation, so this only removes the smoothing's small offset there.
    Quat root = t == 0 ? Quat{} : safe_between(f, kForward);
    q[static_cast<size_t>(t) * J] = root;
    for (const auto& chain : sk.chains) {
      Quat R = root;
      for (size_t j = 0; j + 1 < chain.size(); ++j) {
        const Vec3& u = sk.raw_offsets[chain[j + 1]];
        Vec3 v = unit_or(pos.at(t, chain[j + 1]) - pos.at(t, chain[j]), u);
        Quat loc = inverse(R) * safe_between(u, v);
        q[static_cast<size_t>(t) * J + chain[j + 1]] = loc;
        R = R * loc;
      }
    }
  }
  return q;
}

Joints forward_kinematics(const std::vector<Quat>& q, const std::vector<Vec3>& root, const SkeletonDef& sk,
                          const std::vector<Vec3>& offsets) {
  const int T = static_cast<int>(root.size()), J = sk.num_joints();
  Joints out(T, J);
  for (int t = 0; t < T; ++t) {
    out.at(t, 0) = root[t];
    for (const auto& chain : sk.chains) {
      Quat R = q[static_cast<size_t>(t) * J];
      for (size_t i = 1; i < chain.size(); ++i) {
        R = R * q[static_cast<size_t>(t) * J + chain[i]];
        out.at(t, chain[i]) = rotate(R, offsets[chain[i]]) + out.at(t, chain[i - 1]);
      }
    }
  }
  return out;
}

namespace {

std::vector<Vec3> offsets_of(const Joints& pos, const SkeletonDef& sk) {
  std::vector<Vec3> off(sk.num_joints());
  for (int j = 1; j < sk.num_joints(); ++j) off[j] = sk.raw_offsets[j] * norm(pos.at(0, j) - pos.at(0, sk.parents[j]));
  return off;
}

double max_abs(const Vec3& v) { return std::max({std::fabs(v.x), std::fabs(v.y), std::fabs(v.z)}); }

}  // namespace

Joints uniform_skeleton(const Joints& pos, const SkeletonDef& sk, const std::vector<Vec3>& target) {
  std::vector<Vec3> src = offsets_of(pos, sk);
  const int a = sk.leg_joints[0], b = sk.leg_joints[1];
  double src_leg = max_abs(src[a]) + max_abs(src[b]);
  double tgt_leg = max_abs(target[a]) + max_abs(target[b]);
  if (!(src_leg > 1e-9)) throw Error("uniform skeleton: the clip's leg bones have zero length in frame 0");
  double scale = tgt_leg / src_leg;
  std::vector<Vec3> root(pos.frames);
  for (int t = 0; t < pos.frames; ++t) root[t] = pos.at(t, 0) * scale;
  return forward_kinematics(inverse_kinematics(pos, sk, false), root, sk, target);
}

void check_features(const NdArray& a, const std::string& what, int joints) {
  Layout L{joints};
  if (a.shape.size() != 2 || a.shape[1] != static_cast<size_t>(L.dim()))
    throw Error(what + ": expected HumanML3D features of shape (frames, " + std::to_string(L.dim()) + "), got " +
                a.shape_str());
  if (a.shape[0] < 1) throw Error(what + ": no frames");
  a.require_finite(what);
}

Features extract_features(const Joints& input, const SkeletonDef& sk, const FeatureOptions& opt) {
  const int J = sk.num_joints();
  if (input.joints != J)
    throw Error("features: expected " + std::to_string(J) + " joints, got " + std::to_string(input.joints));
  if (input.frames < 2) throw Error("features: need at least 2 frames, got " + std::to_string(input.frames));
  Layout L{J};
  std::vector<Vec3> target = opt.retarget ? sk.reference_offsets() : offsets_of(input, sk);
  Joints pos = uniform_skeleton(input, sk, target);
  const int T = pos.frames;

  // Put on the floor, first root xz at the origin, facing +Z.
  double floor = pos.p[0].y;
  for (const auto& v : pos.p) floor = std::min(floor, v.y);
  Vec3 origin{pos.at(0, 0).x, 0, pos.at(0, 0).z};
  for (auto& v : pos.p) {
    v.y -= floor;
    v -= origin;
  }
  Vec3 across = (pos.at(0, sk.face[0]) - pos.at(0, sk.face[1])) + (pos.at(0, sk.face[2]) - pos.at(0, sk.face[3]));
  Vec3 forward_init = unit_or(cross(kUp, unit_or(across, {1, 0, 0})), kForward);
  Quat face = safe_between(forward_init, kForward);
  for (auto& v : pos.p) v = rotate(face, v);
  Features out;
  out.global = pos;

  std::vector<Quat> q = inverse_kinematics(pos, sk, true);
  std::vector<Quat> r_rot(T);
  for (int t = 0; t < T; ++t) r_rot[t] = q[static_cast<size_t>(t) * J];

  NdArray& f = out.features;
  f.shape = {static_cast<size_t>(T - 1), static_cast<size_t>(L.dim())};
  f.data.assign(f.size(), 0.0);
  for (int t = 0; t + 1 < T; ++t) {
    double* row = f.data.data() + static_cast<size_t>(t) * L.dim();
    Quat r_vel = r_rot[t + 1] * inverse(r_rot[t]);
    Vec3 vel = rotate(r_rot[t + 1], pos.at(t + 1, 0) - pos.at(t, 0));
    row[0] = std::asin(std::clamp(r_vel.y, -1.0, 1.0));
    row[1] = vel.x;
    row[2] = vel.z;
    row[3] = pos.at(t, 0).y;
    const Vec3 root_xz{pos.at(t, 0).x, 0, pos.at(t, 0).z};
    for (int j = 1; j < J; ++j) {
      Vec3 ric = rotate(r_rot[t], pos.at(t, j) - root_xz);
      row[L.ric() + 3 * (j - 1)] = ric.x;
      row[L.ric() + 3 * (j - 1) + 1] = ric.y;
      row[L.ric() + 3 * (j - 1) + 2] = ric.z;
      Mat3 m = to_matrix(q[static_cast<size_t>(t) * J + j]);
      double* r6 = row + L.rot() + 6 * (j - 1);
      r6[0] = m.m[0][0];
      r6[1] = m.m[1][0];
      r6[2] = m.m[2][0];
      r6[3] = m.m[0][1];
      r6[4] = m.m[1][1];
      r6[5] = m.m[2][1];
    }
    for (int j = 0; j < J; ++j) {
      Vec3 lv = rotate(r_rot[t], pos.at(t + 1, j) - pos.at(t, j));
      row[L.vel() + 3 * j] = lv.x;
      row[L.vel() + 3 * j + 1] = lv.y;
      row[L.vel() + 3 * j + 2] = lv.z;
    }
    auto contact = [&](int joint) {
      Vec3 d = pos.at(t + 1, joint) - pos.at(t, joint);
      return dot(d, d) < opt.feet_threshold ? 1.0 : 0.0;
    };
    int k = 0;
    for (int joint : sk.feet_left)
      if (k < 4) row[L.feet() + k++] = contact(joint);
    for (int joint : sk.feet_right)
      if (k < 4) row[L.feet() + k++] = contact(joint);
  }
  return out;
}

Joints recover_from_ric(const NdArray& a, int J) {
  check_features(a, "recover_from_ric", J);
  Layout L{J};
  const int T = static_cast<int>(a.shape[0]);
  auto row = [&](int t) { return a.data.data() + static_cast<size_t>(t) * L.dim(); };
  Joints out(T, J);
  double angle = 0;
  Vec3 root{0, 0, 0};
  for (int t = 0; t < T; ++t) {
    if (t > 0) angle += row(t - 1)[0];
    Quat inv_rot = inverse(Quat{std::cos(angle), 0, std::sin(angle), 0});
    if (t > 0) root += rotate(inv_rot, Vec3{row(t - 1)[1], 0, row(t - 1)[2]});
    Vec3 r{root.x, row(t)[3], root.z};
    out.at(t, 0) = r;
    for (int j = 1; j < J; ++j) {
      const double* p = row(t) + L.ric() + 3 * (j - 1);
      Vec3 v = rotate(inv_rot, Vec3{p[0], p[1], p[2]});
      out.at(t, j) = {v.x + r.x, v.y, v.z + r.z};
    }
  }
  return out;
}

}  // namespace effort::hml
