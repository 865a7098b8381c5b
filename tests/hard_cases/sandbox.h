// A sandbox for the hard cases: settled grains placed by hand, one grain dropped at a chosen pose,
// every intermediate pose of its pathway checked (no NaN, no interpenetration, judged by the exact
// reference checker), and the number of moves bounded.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <optional>
#include <vector>

#include "falling_grain.h"
#include "finite_volume_grid.h"
#include "grid_view.h"
#include "grain_library.h"
#include "grain_stream.h"
#include "pathway.h"
#include "ray_index.h"
#include "settle3d/scene.h"
#include "settled_store.h"
#include "tests/reference/pack_checker.h"
#include "vertical_drop.h"

namespace s3d::test {

class Sandbox {
 public:
  explicit Sandbox(Scene scene)
      : scene_(std::move(scene)),
        library_(scene_),
        store_(library_.topologies, kCapacity),
        grid_({scene_.box_origin[0], scene_.box_origin[1], scene_.box_origin[2]},
              {scene_.box_size[0], scene_.box_size[1], scene_.box_size[2]}, scene_.box_size[1] + 10.0,
              std::max(library_.largest_diameter, 1e-3), scene_.sides == SidesMode::periodic, store_.capacity()),
        view_(grid_, store_),
        rays_(store_, {scene_.box_origin[0], scene_.box_origin[1], scene_.box_origin[2]}),
        drop_(view_, &rays_, scene_.box_origin[1]),
        pathway_(processes_of(scene_, layers_of(scene_).front()), Boundary::of(scene_), view_, drop_) {}

  // A grain of kind 0 with sieve diameter d (and its class's morphology), posed as given.
  GrainSpec spec(double d, const Eigen::Quaterniond& q, double x, double z) {
    GrainSpec s;
    s.index = next_index_++;
    const GrainKind& kind = scene_.grains[0];
    Rng rng(1, s.index);
    s.prototype = make_prototype(library_.shapes[0], topology(), kind.morphology, d, rng);
    s.orientation = q.normalized();
    s.x = x;
    s.z = z;
    s.mass_g = grain_mass_g(s.prototype.properties.volume, kind.density);
    return s;
  }

  // Places a grain with its CG at cg (no simulation).
  void place(const GrainSpec& s, Vec3 cg) {
    FallingGrain g(s, topology());
    g.set_pose(s.orientation, cg);
    settle_record(s, g);
  }

  // Drops a grain through its pathway. Every move is checked; returns the result. The grain joins
  // the settled grains when it settles.
  PathwayResult drop(const GrainSpec& s, std::optional<FallingGrain>* final_pose = nullptr) {
    FallingGrain g(s, topology());
    moves_ = 0;
    pathway_.on_move = [&](const FallingGrain& moving) { check_pose(moving); };
    const PathwayResult r = pathway_.run(g);
    pathway_.on_move = nullptr;
    check_pose(g);
    EXPECT_FALSE(r.forced_stop) << "hit the step cap";
    // These configurations are awkward, not impossible: the grain must come to rest, not be
    // given up on (removed as jammed).
    EXPECT_NE(r.outcome, Outcome::removed_jammed);
    EXPECT_LE(r.translations + r.rotations, scene_.max_steps);
    if (r.outcome == Outcome::settled) settle_record(s, g);
    if (final_pose) final_pose->emplace(g);
    return r;
  }

  const SettledStore& store() const { return store_; }
  GridView& view() { return view_; }
  const Topology& topology() const { return library_.topologies[library_.shapes[0].topology]; }
  const Scene& scene() const { return scene_; }
  int moves() const { return moves_; }

  // Everything settled so far as a Pack, for the reference checks.
  Pack pack() const {
    Pack p;
    p.scene = scene_;
    PackShape& shape = p.shapes.emplace_back();
    shape.vertex_count = topology().vertex_count;
    for (const Triangle& t : topology().triangles) shape.triangles.push_back({t.v[0], t.v[1], t.v[2]});
    for (std::uint32_t g = 0; g < store_.size(); ++g) {
      PackGrain pg;
      pg.sieve_diameter = store_.grain(g).sieve_diameter;
      pg.cg = {store_.grain(g).cg.x, store_.grain(g).cg.y, store_.grain(g).cg.z};
      p.grains.push_back(pg);
      p.grains.back().first_vertex = p.vertices.size() / 3;
      const auto xs = store_.xs(g), ys = store_.ys(g), zs = store_.zs(g);
      for (std::size_t i = 0; i < xs.size(); ++i) p.vertices.insert(p.vertices.end(), {xs[i], ys[i], zs[i]});
    }
    return p;
  }

 private:
  void settle_record(const GrainSpec& s, const FallingGrain& g) {
    std::vector<Vec3> world;
    g.world_vertices(world);
    SettledGrain rec;
    rec.stream_index = s.index;
    rec.sieve_diameter = s.prototype.sieve_diameter;
    rec.volume = s.prototype.properties.volume;
    rec.bounding_radius = s.prototype.bounding_radius;
    rec.cg = g.cg();
    rec.orientation = g.orientation();
    for (const Vec3& v : world) rec.bounds.grow(v);
    const std::uint32_t id = store_.add(rec, s.prototype.topology, world);
    grid_.insert(id, rec.cg, rec.bounding_radius);
    rays_.update();
  }

  // No NaN anywhere in the pose; no interpenetration with any settled grain (exact checker on
  // the moving grain and its neighbours, shrunk by 1e-6 of their diameter).
  void check_pose(const FallingGrain& g) {
    ++moves_;
    for (const Vec3& v : g.offsets()) ASSERT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z));
    ASSERT_TRUE(std::isfinite(g.cg().x) && std::isfinite(g.cg().y) && std::isfinite(g.cg().z));
    if (!g.placed()) return;
    Pack p = pack();
    PackGrain pg;
    pg.sieve_diameter = g.spec().prototype.sieve_diameter;
    pg.first_vertex = p.vertices.size() / 3;
    p.grains.push_back(pg);
    std::vector<Vec3> world;
    g.world_vertices(world);
    for (const Vec3& v : world) p.vertices.insert(p.vertices.end(), {v.x, v.y, v.z});
    const ref::PackCheck c = ref::check_interpenetration(p, 1e-6);
    ASSERT_TRUE(c.ok()) << "after move " << moves_ << ": " << c.message();
    // Nor below the floor.
    for (const Vec3& v : world) ASSERT_GE(v.y, scene_.box_origin[1] - 1e-9 * pg.sieve_diameter);
  }

  static constexpr std::uint64_t kCapacity = 100000;  // grains a sandbox may hold
  Scene scene_;
  GrainLibrary library_;
  SettledStore store_;
  FiniteVolumeGrid grid_;
  GridView view_;
  RayIndex rays_;
  VerticalDrop drop_;
  Pathway pathway_;
  std::uint64_t next_index_ = 0;
  int moves_ = 0;
};

// Rotation taking unit vector a onto unit vector b.
inline Eigen::Quaterniond rotation_onto(Vec3 a, Vec3 b) {
  return Eigen::Quaterniond::FromTwoVectors(to_eigen(kern::normalized(a)), to_eigen(kern::normalized(b)));
}

}  // namespace s3d::test
