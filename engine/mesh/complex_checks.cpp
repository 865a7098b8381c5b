// Transactions of the surface complex: every edit is checked and kept, or undone.
#include "surface_complex.h"

#include <tetgen.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <unordered_map>
#include <unordered_set>
#include <vector>

namespace s3d::cleanup {

using kern::cross;
using kern::dot;
using kern::norm;
using kern::norm2;

// ---------------------------------------------------------------------------------------------
// Transactions

void Complex::begin() {
  txn_ = Transaction{};
  txn_.open = true;
  txn_.first_face = static_cast<std::uint32_t>(faces_.size());
}

bool Complex::commit(std::int32_t a, std::int32_t b) {
  const bool valid = transaction_valid(a, b);
  if (!valid) rollback();
  txn_ = Transaction{};
  return valid;
}

// Every new face against the faces near it that are not new, and against the other new faces.
// A conflict between faces of one grain (a fold) or of the pair being cleaned up always counts;
// one between other grains only if the faces they replaced (as they were before the transaction)
// did not have it already (grains that touched slightly overlapping stay so until their own
// contact is cleaned up). Then no face of a may meet one of b improperly anywhere.
bool Complex::transaction_valid(std::int32_t a, std::int32_t b) const {
  std::unordered_map<std::uint32_t, Vec3> before;
  for (auto it = txn_.moved.rbegin(); it != txn_.moved.rend(); ++it) before[it->first] = it->second;
  auto old_tri = [&](std::uint32_t f) {
    Tri t = tri(f);
    for (int k = 0; k < 3; ++k) {
      const auto it = before.find(t.id[k]);
      if (it != before.end()) t.p[k] = it->second;
    }
    return t;
  };
  // The face before the transaction that a new face descends from (kNone: none).
  auto origin = [&](std::uint32_t f) {
    while (f != kNone && f >= txn_.first_face) f = parent_[f];
    return f;
  };
  std::vector<std::uint32_t> fresh;
  for (std::uint32_t f = txn_.first_face; f < faces_.size(); ++f)
    if (faces_[f].alive) fresh.push_back(f);

  const Vec3 pad{eps_, eps_, eps_};
  for (std::size_t i = 0; i < fresh.size(); ++i) {
    const std::uint32_t f = fresh[i];
    const Tri tf = tri(f);
    const std::uint32_t of = origin(f);
    const std::vector<std::int32_t> gf = face_grains(faces_[f]);
    auto same_grain = [&](const Face& x) {
      for (std::int32_t g : gf)
        if (face_of(x, g)) return true;
      return false;
    };
    Aabb box;
    for (const Vec3& p : tf.p) box.grow(p);
    bool bad = false;
    visit_faces(box.lo - pad, box.hi + pad, [&](std::uint32_t x) {
      if (bad) return;
      if (x >= txn_.first_face && x <= f) return;  // pairs of new faces: once
      const Face& fx = faces_[x];
      const Tri tx = tri(x);
      // Within one grain's surface nothing is excused, not even one face twice.
      const bool same = same_grain(fx);
      if (same) {
        auto s1 = tf.id, s2 = tx.id;
        std::sort(s1.begin(), s1.end());
        std::sort(s2.begin(), s2.end());
        if (s1 == s2) {
          bad = true;
          return;
        }
      }
      if (!conflict(tf, tx, eps_, angle_eps_)) return;
      const bool the_pair =
          (face_of(faces_[f], a) && face_of(fx, b)) || (face_of(faces_[f], b) && face_of(fx, a));
      const std::uint32_t ox = x >= txn_.first_face ? origin(x) : x;
      if (!same && !the_pair && of != kNone && ox != kNone && of != ox &&
          conflict(old_tri(of), old_tri(ox), eps_, angle_eps_))
        return;
      bad = true;
    });
    if (bad) return false;
  }
  // And the pair itself must be clean now, also where no face was changed.
  return pair_clean(a, b);
}

// No face of a meets one of b other than in shared nodes and edges.
bool Complex::pair_clean(std::int32_t a, std::int32_t b) const {
  const Vec3 pad{eps_, eps_, eps_};
  for (std::uint32_t f : grain_faces_[static_cast<std::size_t>(a)]) {
    if (!faces_[f].alive || !face_of(faces_[f], a) || face_of(faces_[f], b)) continue;
    const Tri tf = tri(f);
    bool bad = false;
    visit_faces(tri_lo(tf) - pad, tri_hi(tf) + pad, [&](std::uint32_t x) {
      if (bad || !face_of(faces_[x], b) || face_of(faces_[x], a)) return;
      bad = conflict(tf, tri(x), eps_, angle_eps_);
    });
    if (bad) return false;
  }
  return true;
}

void Complex::rollback() {
  if (!txn_.open) return;  // nothing begun (or already committed or rolled back)
  for (std::uint32_t f = txn_.first_face; f < faces_.size(); ++f) faces_[f].alive = false;
  for (std::uint32_t f : txn_.killed)
    if (f < txn_.first_face) faces_[f].alive = true;
  for (auto it = txn_.moved.rbegin(); it != txn_.moved.rend(); ++it) pos_[it->first] = it->second;
  for (auto it = txn_.outer_set.rbegin(); it != txn_.outer_set.rend(); ++it)
    faces_[it->first].out = it->second;
  for (const auto& [node, g] : txn_.grains_added) {
    auto& list = node_grains_[node];
    list.erase(std::remove(list.begin(), list.end(), g), list.end());
  }
  for (std::uint32_t n : txn_.forwarded) forward_[n] = n;
  txn_ = Transaction{};
}

}  // namespace s3d::cleanup
