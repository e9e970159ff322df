// consumer RIG INPUT OUTPUT BACKEND DX DY DZ: deforms INPUT to the rig at frame 1 on BACKEND,
// writes OUTPUT, and checks that every point moved by exactly (DX, DY, DZ), which the test's
// rig translates by, and that OUTPUT reads back with every point. Prints the backend and the
// largest error; exit 0 when within 1e-5 (float precision).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <vector>

#include <probedeform/probedeform.hpp>

int main(int argc, char** argv) {
  if (argc != 8) {
    std::cerr << "usage: consumer RIG INPUT OUTPUT BACKEND DX DY DZ\n";
    return 64;
  }
  namespace pd = probedeform::api;
  try {
    const pd::Rig rig = pd::load_rig(argv[1]);
    pd::Points points = pd::load_points(argv[2]);
    const std::vector<double> rest = points.positions();
    pd::DeformerOptions options;
    options.backend = argv[4];
    pd::Deformer deformer(rig, options);
    deformer.deform(points, 1.0);
    pd::save_points(points, argv[3]);
    const double move[3] = {std::atof(argv[5]), std::atof(argv[6]), std::atof(argv[7])};
    const std::vector<double> moved = points.positions();
    const std::size_t written = pd::load_points(argv[3]).point_count();
    double largest = 0.0;
    for (std::size_t i = 0; i < rest.size(); ++i)
      largest = std::max(largest, std::abs(moved[i] - rest[i] - move[i % 3]));
    std::cout << "probedeform " << pd::version() << "\n"
              << "backend: " << deformer.backend() << "\n"
              << "points: " << points.point_count() << " (" << written << " written)\n"
              << "largest error: " << largest << "\n";
    for (const std::string& note : deformer.notes()) std::cout << note << "\n";
    return points.point_count() > 0 && written == points.point_count() && largest <= 1e-5 ? 0 : 1;
  } catch (const probedeform::Error& error) {
    std::cerr << "probedeform: error: " << error.what() << "\n";
    return 2;
  }
}
