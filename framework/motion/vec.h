#pragma once
// Minimal 3-vector and quaternion maths for the motion pipeline (double precision, no torch).
// Quaternions are (w, x, y, z), Hamilton product, as in HumanML3D's quaternion.py.
#include <cmath>

namespace effort {

struct Vec3 {
  double x = 0, y = 0, z = 0;
  Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  Vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
  Vec3& operator+=(const Vec3& o) {
    x += o.x;
    y += o.y;
    z += o.z;
    return *this;
  }
  Vec3& operator-=(const Vec3& o) {
    x -= o.x;
    y -= o.y;
    z -= o.z;
    return *this;
  }
  double& operator[](int i) { return i == 0 ? x : i == 1 ? y : z; }
  double operator[](int i) const { return i == 0 ? x : i == 1 ? y : z; }
};

inline double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
inline Vec3 normalized(const Vec3& a) {
  double n = norm(a);
  return n > 0 ? a * (1.0 / n) : a;
}
inline Vec3 lerp(const Vec3& a, const Vec3& b, double t) { return a + (b - a) * t; }

struct Quat {
  double w = 1, x = 0, y = 0, z = 0;
  Vec3 vec() const { return {x, y, z}; }
};

inline Quat operator*(const Quat& q, const Quat& r) {
  return {q.w * r.w - q.x * r.x - q.y * r.y - q.z * r.z, q.w * r.x + q.x * r.w + q.y * r.z - q.z * r.y,
          q.w * r.y - q.x * r.z + q.y * r.w + q.z * r.x, q.w * r.z + q.x * r.y - q.y * r.x + q.z * r.w};
}
inline Quat inverse(const Quat& q) { return {q.w, -q.x, -q.y, -q.z}; }  // unit quaternions
inline Quat normalized(const Quat& q) {
  double n = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
  return {q.w / n, q.x / n, q.y / n, q.z / n};
}
inline Vec3 rotate(const Quat& q, const Vec3& v) {
  Vec3 u = q.vec();
  Vec3 uv = cross(u, v), uuv = cross(u, uv);
  return v + (uv * q.w + uuv) * 2.0;
}
/// The shortest rotation taking direction v0 onto v1 (HumanML3D's qbetween).
inline Quat between(const Vec3& v0, const Vec3& v1) {
  Vec3 c = cross(v0, v1);
  double w = std::sqrt(dot(v0, v0) * dot(v1, v1)) + dot(v0, v1);
  return normalized(Quat{w, c.x, c.y, c.z});
}
inline Quat axis_angle(const Vec3& axis, double radians) {
  Vec3 a = normalized(axis);
  double s = std::sin(radians / 2);
  return {std::cos(radians / 2), a.x * s, a.y * s, a.z * s};
}

/// Row-major 3x3 rotation matrix of a unit quaternion.
struct Mat3 {
  double m[3][3];
};
inline Mat3 to_matrix(const Quat& q) {
  double r = q.w, i = q.x, j = q.y, k = q.z;
  double s = 2.0 / (r * r + i * i + j * j + k * k);
  return {{{1 - s * (j * j + k * k), s * (i * j - k * r), s * (i * k + j * r)},
           {s * (i * j + k * r), 1 - s * (i * i + k * k), s * (j * k - i * r)},
           {s * (i * k - j * r), s * (j * k + i * r), 1 - s * (i * i + j * j)}}};
}
/// Unit quaternion of a rotation matrix (Shepperd's method, stable for all angles).
Quat from_matrix(const Mat3& m);

}  // namespace effort
