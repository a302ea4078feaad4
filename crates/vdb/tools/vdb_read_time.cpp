// Times a full (not delayed) read of every grid of a .vdb file with the OpenVDB reference
// library: File::open(delayLoad = false) then getGrids(), median of 7 after one warm-up.
//
// From the repository root (as BENCHMARKS.md runs it):
//
//   g++ -std=c++17 -O2 crates/vdb/tools/vdb_read_time.cpp -o /tmp/vdb_read_time -lopenvdb -ltbb
//   /tmp/vdb_read_time target/fog256.vdb
#include <openvdb/openvdb.h>
#include <algorithm>
#include <chrono>
#include <iostream>
#include <vector>

int main(int argc, char** argv) {
    if (argc != 2) {
        std::cerr << "usage: vdb_read_time FILE.vdb\n";
        return 2;
    }
    openvdb::initialize();
    std::vector<double> ms;
    openvdb::Index64 leaves = 0;
    for (int i = 0; i < 8; ++i) {
        auto t0 = std::chrono::steady_clock::now();
        openvdb::io::File f(argv[1]);
        f.open(/*delayLoad=*/false);
        openvdb::GridPtrVecPtr grids = f.getGrids();
        f.close();
        auto t1 = std::chrono::steady_clock::now();
        leaves = 0;
        for (auto& g : *grids) leaves += openvdb::gridPtrCast<openvdb::FloatGrid>(g) ? openvdb::gridPtrCast<openvdb::FloatGrid>(g)->tree().leafCount() : 0;
        if (i > 0) ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    }
    std::sort(ms.begin(), ms.end());
    std::cout << argv[1] << ": " << leaves << " float leaves; reference full read median " << ms[ms.size() / 2]
              << " ms (min " << ms.front() << ", max " << ms.back() << ")\n";
    return 0;
}
