// Writes a two-body snapshot series for check_vtu.py (which recomputes every expected value
// itself): argv[1] = output folder.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <grains/io/vtu.hpp>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_DIR\n", argv[0]);
    return 2;
  }
  try {
    const std::filesystem::path dir = argv[1];
    std::filesystem::create_directories(dir);
    grains::BodyArrays b;
    b.resize(2);
    b.set_position(0, {1e-6, 2e-6, 3e-6});
    b.set_velocity(0, {1e-3, 0.0, 0.0});
    b.set_omega_world(0, {0.0, 0.0, 100.0});
    b.fx[0] = 3e-16;
    b.fy[0] = 4e-16;
    b.set_position(1, {5e-6, 5e-6, 5e-6});
    b.set_velocity(1, {0.0, 0.0, -2e-3});
    b.set_omega_world(1, {10.0, 0.0, 0.0});
    b.fz[1] = -1e-15;
    grains::SphereArrays s;
    s.resize(3);
    const double pos[3][3] = {{1.2e-6, 2e-6, 3e-6}, {1e-6, 2.3e-6, 3e-6}, {5e-6, 5e-6, 5.1e-6}};
    const double rad[3] = {0.1e-6, 0.2e-6, 0.15e-6};
    for (int i = 0; i < 3; ++i) {
      s.x[i] = pos[i][0];
      s.y[i] = pos[i][1];
      s.z[i] = pos[i][2];
      s.radius[i] = rad[i];
      s.owner[i] = i < 2 ? 0 : 1;
    }
    grains::io::PvdWriter pvd(dir / "series.pvd");
    pvd.write_snapshot(0.0, "snapshot_0000.vtu", s, b);
    pvd.write_snapshot(2.5e-4, "snapshot_0001.vtu", s, b);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vtu_sample: %s\n", e.what());
    return 1;
  }
  return 0;
}
