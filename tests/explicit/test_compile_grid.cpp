// The compiler's driver end to end on a small grid: every controller compiled, the blob equal to
// the online QP at sampled parameters and region centres (verify), the cache reused exactly,
// a damaged cache entry solved again, and a blob of another design caught by verify.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/error.hpp"
#include "explicit/blob/blob_writer.hpp"
#include "explicit/compile_grid.hpp"
#include "explicit/verify/verify_grid.hpp"
#include "small_grid.hpp"

using namespace empc::expl;
namespace g = empc::grids;
namespace fs = std::filesystem;

namespace {

using empc::test::small_design;
using empc::test::small_grid;

fs::path temp_dir(const std::string& name) {
  return empc::test::fresh_temp_dir("empc_test_compile_" + name);
}

}  // namespace

TEST(CompileGrid, BlobEqualsTheOnlineQpAtSamplesAndCentres) {
  const g::Grid grid = small_grid();
  CompileOptions o = small_design();
  o.cache_dir = temp_dir("verify");
  const CompileResult res = compile_grid(grid, o);
  ASSERT_EQ(res.controllers.size(), 8u);  // 4 points x (FB, FF)
  EXPECT_EQ(res.jobs, 6);                 // the carried point poses node 0's problems again
  for (const ControllerReport& r : res.controllers) {
    EXPECT_TRUE(r.complete) << r.name;
    if (r.kind == MpcKind::Fb) {
      EXPECT_GT(r.regions, 1) << r.name;  // limits become active
    }
    EXPECT_LE(r.unique_laws, r.regions) << r.name;
    EXPECT_EQ(r.unresolved_leaves, 0) << r.name;
  }
  VerifyOptions v;
  v.compile = o;
  v.samples = 3000;
  v.quiet = true;
  const auto blob = write_blob(res.table, BlobScalar::Float64);
  const auto blob32 = write_blob(res.table, BlobScalar::Float32);
  const VerifyReport rep = verify_blob(grid, blob, &blob32, v);
  EXPECT_EQ(rep.controllers, 8);
  EXPECT_EQ(rep.samples, 8 * 3000 - rep.infeasible);
  EXPECT_EQ(rep.infeasible, 0);
  EXPECT_EQ(rep.controllers_without_centres, 0);
  EXPECT_GT(rep.centres, 8);
  EXPECT_EQ(rep.uncovered, 0);
  EXPECT_LE(rep.max_error, 1e-8);
  EXPECT_GE(rep.float32_max_error, 0.0);
  EXPECT_LT(rep.float32_max_error, 1e-2);
  // Below the look-twice threshold every float32 error counts as not steep.
  EXPECT_EQ(rep.float32_max_error_not_steep, rep.float32_max_error);
}

TEST(CompileGrid, CacheGivesTheSameBlobWithoutSolvingAndSurvivesADamagedEntry) {
  const g::Grid grid = small_grid();
  CompileOptions o = small_design();
  o.cache_dir = temp_dir("cache");
  const CompileResult first = compile_grid(grid, o);
  EXPECT_EQ(first.jobs_solved, first.jobs);
  const CompileResult second = compile_grid(grid, o);
  EXPECT_EQ(second.jobs_solved, 0);
  EXPECT_EQ(write_blob(first.table, BlobScalar::Float64),
            write_blob(second.table, BlobScalar::Float64));
  // Damage one entry: it is reported, solved again, and the result is the same.
  for (const auto& e : fs::directory_iterator(o.cache_dir))
    if (e.path().extension() == ".json") {
      std::ofstream(e.path()) << "{\"format\": \"empc-controller-cache\", \"key\": 3";
      break;
    }
  const CompileResult third = compile_grid(grid, o);
  EXPECT_EQ(third.jobs_solved, 1);
  EXPECT_EQ(write_blob(first.table, BlobScalar::Float64),
            write_blob(third.table, BlobScalar::Float64));
  // A changed design is a different key: nothing is taken from the cache.
  CompileOptions other = o;
  other.formulation.design.constrained_steps = {1, 5, 10};
  EXPECT_EQ(compile_grid(grid, other).jobs_solved, first.jobs);
}

TEST(CompileGrid, VerifyCatchesABlobOfAnotherDesign) {
  const g::Grid grid = small_grid();
  CompileOptions o = small_design();
  CompileOptions other = o;
  other.formulation.design.N = 6;  // another horizon: other laws
  other.formulation.design.constrained_steps = {1, 6};
  const auto blob = write_blob(compile_grid(grid, other).table, BlobScalar::Float64);
  VerifyOptions v;
  v.compile = o;
  v.samples = 2000;
  v.quiet = true;
  const VerifyReport rep = verify_blob(grid, blob, nullptr, v);
  EXPECT_GT(rep.uncovered, 0);
  EXPECT_GT(rep.max_error, 1e-6);
  EXPECT_LT(rep.float32_max_error, 0.0);  // no float32 blob given
}

TEST(CompileGrid, BadPointIsNamed) {
  g::Grid grid = small_grid();
  grid.points[1].fuel_mg = 60;  // harmless
  grid.points[2].tuning.clear();
  grid.points[2].tuning.push_back({5, 0.0, 1.0});  // a region that does not exist
  try {
    compile_grid(grid, small_design());
    FAIL() << "expected an InputError";
  } catch (const empc::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("(1, 0)"), std::string::npos) << e.what();
  }
}

// A compile that leaves regions out of its trees (a large --min-radius): each is reported with
// the error the tree makes inside it, and verify's independent enumeration, whose points do not
// come from the compiled partition, finds the blob wrong there. The default compile keeps every
// region and passes the same check.
TEST(CompileGrid, VerifyFindsTheRegionsATreeLeavesOut) {
  const g::Grid grid = small_grid();
  CompileOptions o = small_design();
  o.min_radius = 0.09;  // unit-box radius: the small regions of these partitions go
  const CompileResult res = compile_grid(grid, o);
  VerifyOptions v;
  v.compile = o;
  v.samples = 200;
  v.quiet = true;
  long left_out = 0;
  double worst = 0;
  for (const ControllerReport& r : res.controllers) {
    for (const LeftOutRegion& region : r.left_out) {
      EXPECT_LT(region.radius, o.min_radius) << r.name;
      EXPECT_GT(region.radius, 0.0) << r.name;
      EXPECT_GE(region.leaves, 1) << r.name;
      worst = std::max(worst, region.max_error);
    }
    left_out += static_cast<long>(r.left_out.size());
    v.left_out[{r.point, r.variant, r.kind == MpcKind::Fb ? 0 : 1}] = r.left_out;
  }
  ASSERT_GT(left_out, 0);
  EXPECT_GT(worst, 1e-6);
  const auto blob = write_blob(res.table, BlobScalar::Float64);
  const VerifyReport rep = verify_blob(grid, blob, nullptr, v);
  EXPECT_TRUE(rep.independent);
  EXPECT_GT(rep.independent_centres, 8);
  EXPECT_GT(rep.independent_wrong, 0);
  EXPECT_GT(rep.independent_max_error, 1e-6);
  EXPECT_EQ(rep.left_out_regions, left_out);
  EXPECT_DOUBLE_EQ(rep.left_out_max_error, worst);
  EXPECT_FALSE(rep.ok(v.tol));
  const nlohmann::json j = rep.to_json();
  EXPECT_GT(j.at("independent_wrong").get<long>(), 0);
  bool listed = false;
  for (const auto& c : j.at("per_controller"))
    for (const auto& miss : c.at("independent").at("misses")) {
      listed = true;
      EXPECT_GT(miss.at("error").get<double>(), v.tol);
      EXPECT_GT(miss.at("radius").get<double>(), 0.0);
    }
  EXPECT_TRUE(listed);

  CompileOptions keep = small_design();  // the default: every region in the tree
  const CompileResult all = compile_grid(grid, keep);
  for (const ControllerReport& r : all.controllers) EXPECT_TRUE(r.left_out.empty()) << r.name;
  VerifyOptions v2 = v;
  v2.compile = keep;
  v2.left_out.clear();
  const VerifyReport clean =
      verify_blob(grid, write_blob(all.table, BlobScalar::Float64), nullptr, v2);
  EXPECT_EQ(clean.independent_wrong, 0);
  EXPECT_LE(clean.independent_max_error, 1e-8);
  EXPECT_EQ(clean.independent_centres, rep.independent_centres);
  EXPECT_TRUE(clean.ok(v2.tol));
}
