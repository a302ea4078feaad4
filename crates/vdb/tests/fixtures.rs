//! Files written by the OpenVDB reference library (tests/data/vdb, made by
//! tools/make_vdb_fixtures.py) read by translucent and compared value by value with the
//! reference library's own dump beside each file; then files written by translucent read back
//! by the reference library (Debian's `pyopenvdb`, skipped with a note when absent).

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::{DVec3, IVec3, Vec3};
use serde_json::Value as Json;
use translucent_vdb::{
    Compression, GridTree, Leaf, Tile, TopologyTree, Transform, Tree, Value, VdbFile, VdbGrid, VdbTopology, VdbValue,
};

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/vdb")
}

fn fixtures() -> Vec<(PathBuf, Json)> {
    let mut out: Vec<(PathBuf, Json)> = std::fs::read_dir(data_dir())
        .expect("tests/data/vdb")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| {
            let dump: Json = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            (p.with_extension("vdb"), dump)
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(out.len() >= 10, "fixtures missing: run tools/make_vdb_fixtures.py");
    out
}

fn ivec(j: &Json) -> IVec3 {
    let a: Vec<i32> = j
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_i64().unwrap() as i32)
        .collect();
    IVec3::new(a[0], a[1], a[2])
}

fn dvec(j: &Json) -> DVec3 {
    let a: Vec<f64> = j.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    DVec3::new(a[0], a[1], a[2])
}

/// A dumped value (number or triple) as a [`Value`] of the grid's type.
fn value(j: &Json, vec3: bool) -> Value {
    if vec3 {
        let v = dvec(j).as_vec3();
        Value::Vec3(Vec3::new(v.x, v.y, v.z))
    } else {
        Value::Float(j.as_f64().unwrap() as f32)
    }
}

fn same(a: Value, b: Value) -> bool {
    // Exact: the dump holds the reference's f32 values printed exactly.
    match (a, b) {
        (Value::Float(x), Value::Float(y)) => x == y,
        (Value::Vec3(x), Value::Vec3(y)) => x == y,
        _ => false,
    }
}

fn leaf_values(g: &VdbGrid, origin: IVec3) -> Option<(Vec<Value>, [u64; 8])> {
    fn get<T: translucent_vdb::VdbValue>(
        t: &Tree<T>,
        o: IVec3,
        f: impl Fn(T) -> Value,
    ) -> Option<(Vec<Value>, [u64; 8])> {
        let l: &Leaf<T> = t.leaf_at(o)?;
        Some((l.values.iter().map(|v| f(*v)).collect(), l.value_mask))
    }
    match &g.tree {
        GridTree::Float(t) => get(t, origin, Value::Float),
        GridTree::Vec3(t) => get(t, origin, Value::Vec3),
    }
}

fn tiles(g: &VdbGrid) -> Vec<(IVec3, u8, Value, bool)> {
    fn conv<T: Copy>(ts: &[Tile<T>], f: impl Fn(T) -> Value) -> Vec<(IVec3, u8, Value, bool)> {
        ts.iter().map(|t| (t.origin, t.level, f(t.value), t.active)).collect()
    }
    match &g.tree {
        GridTree::Float(t) => conv(&t.tiles, Value::Float),
        GridTree::Vec3(t) => conv(&t.tiles, Value::Vec3),
    }
}

/// Compares one grid with its reference dump; returns the number of values compared.
fn compare_grid(file: &str, g: &VdbGrid, d: &Json) -> usize {
    let vec3 = d["value_type"] == "vec3s";
    let ctx = format!("{file} grid {}", g.name);
    assert_eq!(g.name, d["name"].as_str().unwrap(), "{ctx}");
    assert_eq!(
        g.grid_class.as_str(),
        d["class"].as_str().unwrap().to_lowercase().replace('_', " "),
        "{ctx}"
    );
    assert_eq!(g.half, d["half"].as_bool().unwrap(), "{ctx}");
    assert_eq!(g.value_type() == translucent_vdb::ValueType::Vec3, vec3, "{ctx}");
    assert!(same(g.background(), value(&d["background"], vec3)), "{ctx}: background");
    assert_eq!(g.transform.map_type(), d["map_type"].as_str().unwrap(), "{ctx}");
    let pts = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
    for (p, w) in pts.iter().zip(d["index_to_world"].as_array().unwrap()) {
        let got = g.transform.index_to_world(*p);
        assert!(
            (got - dvec(w)).abs().max_element() < 1e-12,
            "{ctx}: index {p} -> {got}, reference {w}"
        );
    }
    assert!(
        (g.transform.voxel_size() - dvec(&d["voxel_size"])).abs().max_element() < 1e-12,
        "{ctx}"
    );
    assert_eq!(
        g.active_voxel_count(),
        d["active_voxel_count"].as_u64().unwrap(),
        "{ctx}"
    );
    let bb = d["active_bbox"].as_array().unwrap();
    assert_eq!(g.index_bounds(), Some((ivec(&bb[0]), ivec(&bb[1]))), "{ctx}");
    let leaves = d["leaves"].as_array().unwrap();
    assert_eq!(
        g.node_counts().0 as u64,
        d["leaf_count"].as_u64().unwrap(),
        "{ctx}: leaf count"
    );
    assert_eq!(
        leaves.len() as u64,
        d["leaf_count"].as_u64().unwrap(),
        "{ctx}: dump covers every leaf"
    );
    let mut compared = 0;
    for l in leaves {
        let origin = ivec(&l["origin"]);
        let (vals, mask) = leaf_values(g, origin).unwrap_or_else(|| panic!("{ctx}: no leaf at {origin}"));
        let want_mask: Vec<u64> = l["mask"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m.as_u64().unwrap())
            .collect();
        assert_eq!(&mask[..], &want_mask[..], "{ctx}: leaf {origin} mask");
        for (n, (got, want)) in vals.iter().zip(l["values"].as_array().unwrap()).enumerate() {
            assert!(
                same(*got, value(want, vec3)),
                "{ctx}: leaf {origin} slot {n}: {got:?} vs {want}"
            );
            compared += 1;
        }
    }
    let mut got_tiles = tiles(g);
    let mut want_tiles: Vec<(IVec3, u8, Value, bool)> = d["tiles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            let level = t["level"].as_u64().unwrap() as u8;
            (
                ivec(&t["min"]),
                level,
                value(&t["value"], vec3),
                t["active"].as_bool().unwrap(),
            )
        })
        .collect();
    let key = |t: &(IVec3, u8, Value, bool)| (t.1, t.0.x, t.0.y, t.0.z);
    got_tiles.sort_by_key(key);
    want_tiles.sort_by_key(key);
    assert_eq!(
        got_tiles.len(),
        want_tiles.len(),
        "{ctx}: tiles {got_tiles:?} vs {want_tiles:?}"
    );
    for (a, b) in got_tiles.iter().zip(&want_tiles) {
        assert!(
            a.0 == b.0 && a.1 == b.1 && a.3 == b.3 && same(a.2, b.2),
            "{ctx}: tile {a:?} vs {b:?}"
        );
        compared += 1;
    }
    for p in d["probes"].as_array().unwrap() {
        let ijk = ivec(&p["ijk"]);
        assert!(same(g.value_at(ijk), value(&p["value"], vec3)), "{ctx}: value_at {ijk}");
        assert_eq!(
            g.is_active(ijk),
            p["active"].as_bool().unwrap(),
            "{ctx}: active at {ijk}"
        );
        compared += 1;
    }
    compared
}

#[test]
fn reference_files_read_value_by_value() {
    let mut seen_maps = std::collections::BTreeSet::new();
    let mut seen = std::collections::BTreeSet::new();
    for (path, dump) in fixtures() {
        let file = VdbFile::read(&path).unwrap_or_else(|e| panic!("{e:#}"));
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let all = dump["grids"].as_array().unwrap();
        let grids: Vec<&Json> = all
            .iter()
            .filter(|g| g["value_type"] == "float" || g["value_type"] == "vec3s")
            .collect();
        assert_eq!(file.grids.len(), grids.len(), "{name}");
        // Grids of other types (bool here) are skipped and listed, not dropped silently.
        let skipped: Vec<&str> = all
            .iter()
            .filter(|g| !grids.contains(g))
            .map(|g| g["name"].as_str().unwrap())
            .collect();
        let got: Vec<&str> = file.skipped.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(got, skipped, "{name}");
        let flags = dump["compression"].as_u64().unwrap() as u32;
        let mut n = 0;
        for (g, d) in file.grids.iter().zip(grids) {
            // OpenVDB clears ZIP on fog volumes and level sets when it writes them.
            let class_ok = g.compression.flags() == flags || g.compression.flags() == flags & !1;
            assert!(class_ok, "{name}: flags {:?} vs {flags}", g.compression);
            n += compare_grid(&name, g, d);
            seen_maps.insert(g.transform.map_type());
            seen.insert((
                g.value_type() == translucent_vdb::ValueType::Vec3,
                g.half,
                g.compression.describe(),
            ));
        }
        println!("{name}: {n} values equal to the reference");
    }
    assert_eq!(seen_maps.len(), 7, "every linear map type is covered: {seen_maps:?}");
    let inst = VdbFile::read(&data_dir().join("instance_and_bool.vdb")).unwrap();
    assert_eq!(
        inst.grids[1].instance_parent.as_deref(),
        Some("density"),
        "the fixture holds a real instance"
    );
    println!("covered: {seen:?}");
}

/// Bitwise equality of two trees (leaves in order with origins, masks and values; tiles;
/// background), so NaNs from corrupt bytes compare equal to themselves.
fn same_tree<T: VdbValue>(a: &Tree<T>, b: &Tree<T>) -> bool {
    let bits = |v: &T| v.components().map(f32::to_bits);
    let leaf = |x: &Leaf<T>, y: &Leaf<T>| {
        x.origin == y.origin && x.value_mask == y.value_mask && x.values.iter().map(bits).eq(y.values.iter().map(bits))
    };
    let tile = |x: &Tile<T>, y: &Tile<T>| {
        (x.origin, x.level, x.active) == (y.origin, y.level, y.active) && bits(&x.value) == bits(&y.value)
    };
    bits(&a.background) == bits(&b.background)
        && a.leaves.len() == b.leaves.len()
        && a.leaves.iter().zip(&b.leaves).all(|(x, y)| leaf(x, y))
        && a.tiles.len() == b.tiles.len()
        && a.tiles.iter().zip(&b.tiles).all(|(x, y)| tile(x, y))
}

#[test]
fn stream_reads_every_fixture_like_the_full_reader() {
    let mut compared = 0;
    for (path, dump) in fixtures() {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let full = VdbFile::read(&path).unwrap();
        let (mapped, topo) = VdbTopology::open(&path).unwrap();
        let data = mapped.bytes();
        assert_eq!(
            data,
            &std::fs::read(&path).unwrap()[..],
            "{name}: the map holds the file"
        );
        assert_eq!(topo.header.version, full.header.version);
        assert_eq!(topo.skipped, full.skipped, "{name}");
        assert_eq!(topo.grids.len(), full.grids.len(), "{name}");
        let dumps: Vec<&Json> = dump["grids"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|g| g["value_type"] == "float" || g["value_type"] == "vec3s")
            .collect();
        for ((t, g), d) in topo.grids.iter().zip(&full.grids).zip(dumps) {
            let ctx = format!("{name} grid {}", g.name);
            // What `info` shows, from the topology alone.
            assert_eq!(
                (&t.name, &t.grid_class, t.half),
                (&g.name, &g.grid_class, g.half),
                "{ctx}"
            );
            assert_eq!(
                (t.compression, t.transform, &t.metadata),
                (g.compression, g.transform, &g.metadata)
            );
            assert_eq!(t.instance_parent, g.instance_parent, "{ctx}");
            assert_eq!(t.value_type(), g.value_type());
            assert!(same(t.background(), g.background()), "{ctx}");
            assert_eq!(t.active_voxel_count(), g.active_voxel_count(), "{ctx}");
            assert_eq!(t.node_counts(), g.node_counts(), "{ctx}");
            assert_eq!(t.index_bounds(), g.index_bounds(), "{ctx}");
            assert_eq!(t.world_bounds(), g.world_bounds(), "{ctx}");
            // Every leaf decoded from its buffer offset: today's reader's tree, bit for bit.
            let tree = match (&t.tree, &g.tree) {
                (TopologyTree::Float(s), GridTree::Float(f)) => {
                    let r = s.read_tree(data).unwrap();
                    assert!(same_tree(&r, f), "{ctx}");
                    GridTree::Float(r.into())
                }
                (TopologyTree::Vec3(s), GridTree::Vec3(f)) => {
                    let r = s.read_tree(data).unwrap();
                    assert!(same_tree(&r, f), "{ctx}");
                    GridTree::Vec3(r.into())
                }
                _ => panic!("{ctx}: value types differ"),
            };
            // And the reference library's dump, value by value.
            let streamed = VdbGrid { tree, ..g.clone() };
            compared += compare_grid(&name, &streamed, d);
        }
    }
    assert!(compared > 10_000, "{compared} values compared");
}

#[test]
fn stream_leaves_decode_in_any_order() {
    // Leaves are independent: decoding them back to front from the offsets of one walk gives
    // the values of the walk's own order (what a parallel decode relies on).
    let path = data_dir().join("float_blosc.vdb");
    let (mapped, topo) = VdbTopology::open(&path).unwrap();
    let t = topo.grids[0].float_tree().unwrap();
    let bufs: Vec<_> = t.buffers(mapped.bytes()).collect::<Result<_, _>>().unwrap();
    assert_eq!(bufs.len(), t.leaves.len());
    assert!(bufs.len() > 1, "the fixture has several leaves");
    assert!(
        bufs.windows(2).all(|w| w[0].end == w[1].offset),
        "buffers are contiguous"
    );
    assert_eq!(bufs.last().unwrap().end, t.buffer_range().end);
    let tree = t.read_tree(mapped.bytes()).unwrap();
    for b in bufs.iter().rev() {
        let mut v = [f32::NAN; 512];
        t.decode_leaf(mapped.bytes(), b, &mut v).unwrap();
        assert_eq!(&v, &*tree.leaves[b.leaf].values);
    }
    // A buffer offset that is not a leaf's start is an error, not a panic.
    let mut v = [0.0f32; 512];
    let wrong = translucent_vdb::LeafBuffer {
        offset: bufs[0].offset + 1,
        ..bufs[0]
    };
    assert!(t.decode_leaf(mapped.bytes(), &wrong, &mut v).is_err());
}

#[test]
fn level_set_keeps_background_and_inside_values() {
    let file = VdbFile::read(&data_dir().join("level_set.vdb")).unwrap();
    let g = &file.grids[0];
    let Value::Float(bg) = g.background() else {
        panic!("float grid")
    };
    assert_eq!(g.grid_class, translucent_vdb::GridClass::LevelSet);
    assert!(bg > 0.0);
    // Centre (0.5, -0.5, 1.0) world = index (1, -1, 2) with 0.5 voxels: deep inside.
    assert_eq!(
        g.value_at(IVec3::new(1, -1, 2)),
        Value::Float(-bg),
        "inside reads -background"
    );
    assert_eq!(
        g.value_at(IVec3::new(100, 0, 0)),
        Value::Float(bg),
        "outside reads +background"
    );
}

/// A grid exercising every writer path: leaves with mixed inactive values, tiles at all levels.
fn sample_grid(vec3: bool, half: bool, compression: Compression, transform: Transform) -> VdbGrid {
    fn build<T: translucent_vdb::VdbValue>(bg: T, f: impl Fn(i32) -> T) -> Tree<T> {
        let mut leaves = Vec::new();
        for (k, o) in [
            IVec3::ZERO,
            IVec3::new(8, 0, 0),
            IVec3::new(-16, 8, 4096),
            IVec3::new(128, -8, 0),
        ]
        .into_iter()
        .enumerate()
        {
            let mut values = Box::new([bg; 512]);
            let mut mask = [0u64; 8];
            for (n, v) in values.iter_mut().enumerate() {
                let i = n as i32 * 7 + k as i32;
                if i % 3 != 0 {
                    *v = f(i % 97);
                    mask[n / 64] |= 1 << (n % 64);
                } else if k == 1 {
                    *v = f(-1);
                } else if k == 2 {
                    *v = f(i % 5);
                }
            }
            leaves.push(Leaf {
                origin: o,
                values,
                value_mask: mask,
            });
        }
        let tiles = vec![
            Tile {
                origin: IVec3::new(16, 16, 16),
                level: 1,
                value: f(3),
                active: true,
            },
            Tile {
                origin: IVec3::new(256, 0, 0),
                level: 2,
                value: f(4),
                active: true,
            },
            Tile {
                origin: IVec3::new(384, 0, 0),
                level: 2,
                value: f(5),
                active: false,
            },
            Tile {
                origin: IVec3::new(8192, 0, 0),
                level: 3,
                value: f(6),
                active: true,
            },
        ];
        Tree::new(bg, leaves, tiles).unwrap()
    }
    let tree = if vec3 {
        GridTree::Vec3(
            build(Vec3::new(0.5, 0.0, -1.0), |i| {
                Vec3::new(i as f32 * 0.25, -i as f32, 1.0)
            })
            .into(),
        )
    } else {
        GridTree::Float(build(0.5, |i| i as f32 * 0.125).into())
    };
    let mut g = VdbGrid::new(if vec3 { "color" } else { "density" }, transform, tree);
    g.half = half;
    g.compression = compression;
    if vec3 {
        g.grid_class = translucent_vdb::GridClass::Unknown;
    }
    g
}

fn export_cases() -> Vec<(String, VdbGrid)> {
    let tr = DVec3::new(1.0, -2.0, 0.5);
    let affine = glam::DMat4::from_translation(tr)
        * glam::DMat4::from_rotation_y(0.3)
        * glam::DMat4::from_scale(DVec3::new(0.5, 0.25, 1.0));
    let maps = [
        Transform::UniformScale {
            scale: DVec3::splat(0.5),
        },
        Transform::UniformScaleTranslate {
            scale: DVec3::splat(0.1),
            translation: tr,
        },
        Transform::Scale {
            scale: DVec3::new(0.5, 1.0, 2.0),
        },
        Transform::ScaleTranslate {
            scale: DVec3::new(0.5, 1.0, 2.0),
            translation: tr,
        },
        Transform::Translation { translation: tr },
        Transform::Affine {
            world_from_index: affine,
        },
        Transform::Unitary {
            world_from_index: glam::DMat4::from_rotation_z(0.7),
        },
    ];
    let comps = [
        Compression::DEFAULT,
        Compression::ZIP,
        Compression::NONE,
        Compression {
            active_mask: false,
            ..Compression::ZIP
        },
        Compression {
            zip: false,
            ..Compression::ZIP
        },
    ];
    let mut out = Vec::new();
    let mut k = 0;
    for vec3 in [false, true] {
        for half in [false, true] {
            for comp in comps {
                let t = maps[k % maps.len()];
                k += 1;
                out.push((
                    format!("out_{vec3}_{half}_{}", comp.flags()),
                    sample_grid(vec3, half, comp, t),
                ));
            }
        }
    }
    // A baked grid built the way an exporter would: active voxels only.
    let voxels = (0..40).map(|i| (IVec3::new(i - 20, i % 7, -(i % 5)), i as f32 * 0.25));
    let mut g = VdbGrid::new(
        "baked",
        Transform::uniform(0.05, DVec3::new(-1.0, 0.0, 0.5)),
        GridTree::Float(Tree::from_active_voxels(0.0, voxels).into()),
    );
    g.grid_class = translucent_vdb::GridClass::LevelSet;
    out.push(("out_baked".into(), g));
    out
}

#[test]
fn written_files_read_back_identically_here() {
    for (name, g) in export_cases() {
        let bytes = VdbFile::new(vec![g.clone()]).to_bytes().unwrap();
        let back = VdbFile::parse(&bytes).unwrap_or_else(|e| panic!("{name}: {e}"));
        let h = &back.grids[0];
        assert_eq!(
            (h.name.as_str(), &h.grid_class, h.half, h.compression),
            (g.name.as_str(), &g.grid_class, g.half, g.compression)
        );
        assert_eq!(h.transform, g.transform, "{name}");
        assert_eq!(h.active_voxel_count(), g.active_voxel_count(), "{name}");
        for ijk in [
            IVec3::ZERO,
            IVec3::new(9, 1, 2),
            IVec3::new(-10, 12, 4099),
            IVec3::new(20, 20, 20),
            IVec3::new(300, 5, 5),
            IVec3::new(400, 1, 1),
            IVec3::new(9000, 1, 1),
            IVec3::new(-1, -1, -1),
        ] {
            let round = |v: Value| match v {
                Value::Float(x) if g.half => Value::Float(half::f16::from_f32(x).to_f32()),
                Value::Vec3(x) if g.half => Value::Vec3(x.to_array().map(|c| half::f16::from_f32(c).to_f32()).into()),
                v => v,
            };
            assert_eq!(h.value_at(ijk), round(g.value_at(ijk)), "{name} at {ijk}");
        }
    }
}

/// Debian's python with the OpenVDB binding, if installed.
fn reference_python() -> Option<PathBuf> {
    let py = PathBuf::from("/usr/bin/python3");
    let ok = Command::new(&py)
        .args(["-c", "import pyopenvdb"])
        .output()
        .is_ok_and(|o| o.status.success());
    ok.then_some(py)
}

#[test]
fn written_files_read_back_identically_by_the_reference_library() {
    let Some(py) = reference_python() else {
        println!("SKIPPED: /usr/bin/python3 with pyopenvdb not found (apt-get install python3-openvdb)");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/vdb_dump.py");
    for (name, g) in export_cases() {
        let path = dir.path().join(format!("{name}.vdb"));
        let file = VdbFile::new(vec![g.clone()]);
        file.write(&path).unwrap();
        let json_path = dir.path().join(format!("{name}.json"));
        let out = Command::new(&py)
            .arg(&script)
            .arg(&path)
            .arg(&json_path)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: reference library failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let dump: Json = serde_json::from_str(&std::fs::read_to_string(&json_path).unwrap()).unwrap();
        // The reference's dump of our file must match our own grid value by value.
        let ours = VdbFile::parse(&std::fs::read(&path).unwrap()).unwrap();
        let n = compare_grid(&name, &ours.grids[0], &dump["grids"][0]);
        assert_eq!(dump["grids"][0]["map_type"], g.transform.map_type(), "{name}");
        // The reference command-line tool lists it too (libopenvdb-tools), when installed.
        if let Ok(o) = Command::new("vdb_print").arg("-l").arg(&path).output() {
            assert!(
                o.status.success(),
                "{name}: vdb_print: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            assert!(
                String::from_utf8_lossy(&o.stdout).contains(&g.name),
                "{name}: vdb_print lists the grid"
            );
        }
        println!("{name}: reference read {n} values identically");
    }
}

#[test]
fn reference_files_survive_our_writer() {
    // Read each reference file, write it back with translucent, and compare both our reading
    // and (when installed) the reference library's reading of the copy with the original dump.
    let py = reference_python();
    if py.is_none() {
        println!("NOTE: /usr/bin/python3 with pyopenvdb not found; checking the copies with our reader only");
    }
    let dir = tempfile::tempdir().unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/vdb_dump.py");
    for (path, dump) in fixtures() {
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let file = VdbFile::read(&path).unwrap();
        let copy = dir.path().join(&name);
        file.write(&copy).unwrap();
        let again = VdbFile::read(&copy).unwrap();
        let grids: Vec<&Json> = dump["grids"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|g| g["value_type"] != "bool")
            .collect();
        for (g, d) in again.grids.iter().zip(&grids) {
            compare_grid(&format!("copy of {name}"), g, d);
        }
        if let Some(py) = &py {
            let json_path = copy.with_extension("json");
            let out = Command::new(py)
                .arg(&script)
                .arg(&copy)
                .arg(&json_path)
                .output()
                .unwrap();
            assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
            let theirs: Json = serde_json::from_str(&std::fs::read_to_string(&json_path).unwrap()).unwrap();
            for (g, d) in again.grids.iter().zip(theirs["grids"].as_array().unwrap()) {
                compare_grid(&format!("reference reading our copy of {name}"), g, d);
            }
        }
    }
}
