// Re-writes every grid of a .vdb file with the OpenVDB reference library, choosing the
// per-file compression flags and optionally replacing each grid's transform with a map type
// that pyopenvdb cannot create (TranslationMap, UnitaryMap). Used by make_vdb_fixtures.py.
//
//   vdb_rewrite IN OUT FLAGS [translation X Y Z | unitary AXIS_X AXIS_Y AXIS_Z ANGLE_RAD]
//
// FLAGS is OpenVDB's io compression bit set: ZIP = 1, ACTIVE_MASK = 2, BLOSC = 4.
#include <openvdb/openvdb.h>
#include <openvdb/math/Maps.h>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>

// A transform holding exactly `map`: the Transform constructor would simplify a translation
// or unitary map to a scale-translate or affine map, but Transform::read keeps the type.
static openvdb::math::Transform::Ptr exact_transform(const openvdb::math::MapBase& map) {
    std::stringstream ss(std::ios::in | std::ios::out | std::ios::binary);
    openvdb::io::setCurrentVersion(ss);
    openvdb::writeString(ss, map.type());
    map.write(ss);
    openvdb::math::Transform::Ptr xf = openvdb::math::Transform::createLinearTransform();
    xf->read(ss);
    return xf;
}

int main(int argc, char** argv) {
    if (argc < 4) {
        std::cerr << "usage: vdb_rewrite IN OUT FLAGS [translation X Y Z | unitary AX AY AZ ANGLE]\n";
        return 2;
    }
    openvdb::initialize();
    openvdb::io::File in(argv[1]);
    in.open();
    openvdb::GridPtrVecPtr grids = in.getGrids();
    openvdb::MetaMap::Ptr meta = in.getMetadata();
    in.close();
    openvdb::math::MapBase::Ptr map;
    if (argc >= 5 && std::string(argv[4]) == "translation" && argc == 8) {
        openvdb::Vec3d t(std::atof(argv[5]), std::atof(argv[6]), std::atof(argv[7]));
        map.reset(new openvdb::math::TranslationMap(t));
    } else if (argc >= 5 && std::string(argv[4]) == "unitary" && argc == 9) {
        openvdb::Vec3d axis(std::atof(argv[5]), std::atof(argv[6]), std::atof(argv[7]));
        map.reset(new openvdb::math::UnitaryMap(axis, std::atof(argv[8])));
    } else if (argc != 4) {
        std::cerr << "bad map arguments\n";
        return 2;
    }
    for (auto& g : *grids) {
        if (map) g->setTransform(exact_transform(*map));
    }
    openvdb::io::File out(argv[2]);
    out.setCompression(static_cast<uint32_t>(std::atoi(argv[3])));
    out.write(*grids, *meta);
    out.close();
    return 0;
}
