//! The in-memory sparse tree of one grid: leaves of 8³ voxels and constant tiles, in index
//! space (voxel `(i, j, k)` at index point `(i, j, k)`; OpenVDB's standard 5-4-3 layout).
//!
//! A tile's `level` says which node held it: 1 = a lower internal node's slot (8³ voxels),
//! 2 = an upper internal node's slot (128³), 3 = a root tile (4096³). Leaves (in file order)
//! and tiles (sorted by level, then origin x, y, z) are plain lists for a consumer such as a
//! sparse grid cache to iterate. [`Tree::value_at`] is a hash lookup of the leaf, then binary
//! searches of the tiles from the finest level up, then the background. Tiles are not hashed:
//! an upper node can hold 32768 of them, and a second index would double their memory.
//!
//! Only tiles that are active or differ from the background are kept; inactive background
//! slots are what an absent entry means.

use std::collections::HashMap;

use glam::IVec3;

use super::bytes::{Cursor, VdbResult};
use super::values::VdbValue;

/// Voxels per leaf.
pub const LEAF_VOXELS: usize = 512;

/// log2 of the node edge in voxels for levels 0 (leaf) to 3 (root tile).
pub const LOG2_EDGE: [u32; 4] = [3, 3, 7, 12];

/// A bit mask (OpenVDB `NodeMask`), stored as `u64` words, bit `i` = `word[i / 64] >> (i % 64)`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Mask {
    /// The words, `len / 64` of them.
    pub words: Vec<u64>,
}

impl Mask {
    /// An all-off mask of `n` bits (`n` a multiple of 64).
    pub fn new(n: usize) -> Mask {
        Mask { words: vec![0; n / 64] }
    }

    /// Reads an `n`-bit mask.
    pub fn read(c: &mut Cursor, n: usize) -> VdbResult<Mask> {
        let b = c.take(n / 8, "node mask")?;
        Ok(Mask {
            words: b
                .chunks_exact(8)
                .map(|w| u64::from_le_bytes(w.try_into().unwrap_or([0; 8])))
                .collect(),
        })
    }

    /// Appends the mask bytes.
    pub fn write(&self, out: &mut Vec<u8>) {
        self.words.iter().for_each(|w| out.extend_from_slice(&w.to_le_bytes()));
    }

    /// Bit `i`.
    pub fn get(&self, i: usize) -> bool {
        self.words[i / 64] >> (i % 64) & 1 != 0
    }

    /// Sets bit `i`.
    pub fn set(&mut self, i: usize, on: bool) {
        let (w, b) = (i / 64, i % 64);
        self.words[w] = (self.words[w] & !(1 << b)) | ((on as u64) << b);
    }

    /// Number of set bits.
    pub fn count_on(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Indices of the set bits, ascending.
    pub fn iter_on(&self) -> impl Iterator<Item = usize> + '_ {
        self.words.iter().enumerate().flat_map(|(wi, &w)| {
            let mut w = w;
            std::iter::from_fn(move || {
                if w == 0 {
                    return None;
                }
                let b = w.trailing_zeros() as usize;
                w &= w - 1;
                Some(wi * 64 + b)
            })
        })
    }
}

/// A leaf: 8³ voxels with their active mask.
#[derive(Clone, Debug, PartialEq)]
pub struct Leaf<T> {
    /// Index of voxel 0 (a multiple of 8 on each axis).
    pub origin: IVec3,
    /// Values, x-major: slot `(x & 7) << 6 | (y & 7) << 3 | (z & 7)`.
    pub values: Box<[T; LEAF_VOXELS]>,
    /// Active voxels (512 bits).
    pub value_mask: [u64; 8],
}

impl<T: VdbValue> Leaf<T> {
    /// The slot of voxel `ijk` inside its leaf.
    pub fn slot(ijk: IVec3) -> usize {
        ((ijk.x & 7) << 6 | (ijk.y & 7) << 3 | (ijk.z & 7)) as usize
    }

    /// The index coordinate of slot `n`.
    pub fn voxel(&self, n: usize) -> IVec3 {
        self.origin + IVec3::new((n >> 6) as i32, (n >> 3 & 7) as i32, (n & 7) as i32)
    }

    /// Whether slot `n` is active.
    pub fn is_active(&self, n: usize) -> bool {
        self.value_mask[n / 64] >> (n % 64) & 1 != 0
    }

    /// Active voxels in this leaf.
    pub fn active_count(&self) -> u64 {
        self.value_mask.iter().map(|w| w.count_ones() as u64).sum()
    }
}

/// A constant region: a whole node slot holding one value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tile<T> {
    /// Index of the tile's first voxel (a multiple of its edge on each axis).
    pub origin: IVec3,
    /// 1 = 8³ (lower internal node slot), 2 = 128³ (upper internal node slot), 3 = 4096³ (root).
    pub level: u8,
    /// The value of every voxel in the tile.
    pub value: T,
    /// Whether the tile's voxels are active.
    pub active: bool,
}

impl<T> Tile<T> {
    /// Voxels along one edge of the tile.
    pub fn edge(&self) -> i64 {
        1i64 << LOG2_EDGE[self.level as usize]
    }
}

/// A grid's sparse tree.
#[derive(Clone, Debug)]
pub struct Tree<T> {
    /// Value of every voxel not in a leaf or tile.
    pub background: T,
    /// Leaves, in file order.
    pub leaves: Vec<Leaf<T>>,
    /// Tiles that are active or differ from the background, sorted by level then origin.
    pub tiles: Vec<Tile<T>>,
    leaf_index: HashMap<IVec3, u32>,
}

fn tile_key<T>(t: &Tile<T>) -> (u8, i32, i32, i32) {
    (t.level, t.origin.x, t.origin.y, t.origin.z)
}

/// Checks tile levels and alignment, sorts the tiles by level then origin (the order
/// [`Tree::tile_at`] searches) and refuses two tiles at one node.
pub(crate) fn check_tiles<T>(tiles: &mut [Tile<T>]) -> Result<(), String> {
    for t in tiles.iter() {
        if !(1..=3).contains(&t.level) {
            return Err(format!("tile level {} is not 1-3", t.level));
        }
        let m = (1 << LOG2_EDGE[t.level as usize]) - 1;
        if t.origin & m != IVec3::ZERO {
            return Err(format!("level-{} tile origin {} is not aligned", t.level, t.origin));
        }
    }
    tiles.sort_unstable_by_key(tile_key);
    if let Some(w) = tiles.windows(2).find(|w| tile_key(&w[0]) == tile_key(&w[1])) {
        return Err(format!("two level-{} tiles at {}", w[0].level, w[0].origin));
    }
    Ok(())
}

/// Inclusive bounds of the active voxels of one leaf mask, relative to the leaf origin, from
/// its words instead of its bits (a leaf is 8 words, one per x; byte y of a word holds z):
/// the topology-only reader computes the bounds of a billion voxels this way in milliseconds.
pub(crate) fn mask_bounds(mask: &[u64; 8]) -> Option<(IVec3, IVec3)> {
    let x0 = mask.iter().position(|&w| w != 0)?;
    let x1 = 7 - mask.iter().rev().position(|&w| w != 0)?;
    let yz = mask.iter().fold(0u64, |a, &w| a | w);
    let y0 = (yz.trailing_zeros() / 8) as i32;
    let y1 = (7 - yz.leading_zeros() / 8) as i32;
    let z = yz.to_le_bytes().iter().fold(0u8, |a, &b| a | b);
    let z0 = z.trailing_zeros() as i32;
    let z1 = 7 - z.leading_zeros() as i32;
    Some((IVec3::new(x0 as i32, y0, z0), IVec3::new(x1 as i32, y1, z1)))
}

/// Active voxels of leaves (given by their masks) and tiles, saturating: a (huge, hostile)
/// file could list enough active root tiles to overflow.
pub(crate) fn count_active<'a, T: 'a>(masks: impl Iterator<Item = &'a [u64; 8]>, tiles: &[Tile<T>]) -> u64 {
    let leaves = masks
        .map(|m| m.iter().map(|w| w.count_ones() as u64).sum::<u64>())
        .fold(0u64, u64::saturating_add);
    let tiles = tiles.iter().filter(|t| t.active).map(|t| (t.edge() as u64).pow(3));
    tiles.fold(leaves, u64::saturating_add)
}

/// Inclusive index bounds of the active voxels of leaves (origin and mask) and tiles.
pub(crate) fn bounds_active<'a, T: 'a>(
    leaves: impl Iterator<Item = (IVec3, &'a [u64; 8])>,
    tiles: &[Tile<T>],
) -> Option<(IVec3, IVec3)> {
    let mut b: Option<(IVec3, IVec3)> = None;
    let mut add = |lo: IVec3, hi: IVec3| {
        b = Some(b.map_or((lo, hi), |(a, c)| (a.min(lo), c.max(hi))));
    };
    for (origin, mask) in leaves {
        if let Some((lo, hi)) = mask_bounds(mask) {
            add(origin + lo, origin + hi);
        }
    }
    for t in tiles.iter().filter(|t| t.active) {
        add(t.origin, t.origin + IVec3::splat((t.edge() - 1) as i32));
    }
    b
}

/// Leaves and tiles that do not make a tree: [`Tree::new`] refuses them, naming the entry.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct InvalidTree(pub String);

impl From<String> for InvalidTree {
    fn from(s: String) -> Self {
        InvalidTree(s)
    }
}

impl<T: VdbValue> Tree<T> {
    /// Builds a tree from leaves and tiles. Fails (with a message) when two entries cover the
    /// same node, a node origin is not aligned, or a tile level is not 1-3.
    pub fn new(background: T, leaves: Vec<Leaf<T>>, mut tiles: Vec<Tile<T>>) -> Result<Tree<T>, InvalidTree> {
        let mut leaf_index = HashMap::with_capacity(leaves.len());
        for (i, l) in leaves.iter().enumerate() {
            if l.origin & 7 != IVec3::ZERO {
                return Err(format!("leaf origin {} is not a multiple of 8", l.origin).into());
            }
            if leaf_index.insert(l.origin, i as u32).is_some() {
                return Err(format!("two leaves at {}", l.origin).into());
            }
        }
        check_tiles(&mut tiles)?;
        Ok(Tree {
            background,
            leaves,
            tiles,
            leaf_index,
        })
    }

    /// A tree of leaves holding the given active voxels (every other voxel of a touched leaf
    /// is inactive background). For writing baked grids: `VdbGrid::new` plus
    /// `VdbFile::write`. A voxel given twice keeps its last value.
    pub fn from_active_voxels(background: T, voxels: impl IntoIterator<Item = (IVec3, T)>) -> Tree<T> {
        let mut index: HashMap<IVec3, usize> = HashMap::new();
        let mut leaves: Vec<Leaf<T>> = Vec::new();
        for (ijk, v) in voxels {
            let origin = ijk & !7;
            let i = *index.entry(origin).or_insert_with(|| {
                leaves.push(Leaf {
                    origin,
                    values: Box::new([background; LEAF_VOXELS]),
                    value_mask: [0; 8],
                });
                leaves.len() - 1
            });
            let n = Leaf::<T>::slot(ijk);
            leaves[i].values[n] = v;
            leaves[i].value_mask[n / 64] |= 1 << (n % 64);
        }
        let leaf_index = index.into_iter().map(|(o, i)| (o, i as u32)).collect();
        Tree {
            background,
            leaves,
            tiles: Vec::new(),
            leaf_index,
        }
    }

    /// The leaf holding voxel `ijk`, if any.
    pub fn leaf_at(&self, ijk: IVec3) -> Option<&Leaf<T>> {
        self.leaf_index.get(&(ijk & !7)).map(|&i| &self.leaves[i as usize])
    }

    /// The tile covering voxel `ijk`, if any (finest level first).
    pub fn tile_at(&self, ijk: IVec3) -> Option<&Tile<T>> {
        (1..=3u8).find_map(|level| {
            let o = ijk & !((1 << LOG2_EDGE[level as usize]) - 1);
            let i = self
                .tiles
                .binary_search_by_key(&(level, o.x, o.y, o.z), tile_key)
                .ok()?;
            Some(&self.tiles[i])
        })
    }

    /// The value of voxel `ijk` and whether it is active: its leaf, else its tile, else the
    /// background (inactive).
    pub fn probe(&self, ijk: IVec3) -> (T, bool) {
        if let Some(l) = self.leaf_at(ijk) {
            let n = Leaf::<T>::slot(ijk);
            return (l.values[n], l.is_active(n));
        }
        match self.tile_at(ijk) {
            Some(t) => (t.value, t.active),
            None => (self.background, false),
        }
    }

    /// The value of voxel `ijk`.
    pub fn value_at(&self, ijk: IVec3) -> T {
        self.probe(ijk).0
    }

    /// Active voxels: active leaf voxels plus the voxels of active tiles.
    pub fn active_voxel_count(&self) -> u64 {
        count_active(self.leaves.iter().map(|l| &l.value_mask), &self.tiles)
    }

    /// Inclusive index bounds `(min, max)` of the active voxels, `None` when there are none.
    pub fn active_bounds(&self) -> Option<(IVec3, IVec3)> {
        bounds_active(self.leaves.iter().map(|l| (l.origin, &l.value_mask)), &self.tiles)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookup_prefers_leaf_then_finest_tile_then_background() {
        let mut values = Box::new([0.0f32; LEAF_VOXELS]);
        values[Leaf::<f32>::slot(IVec3::new(-7, 1, 2))] = 5.0;
        let mut mask = [0u64; 8];
        let n = Leaf::<f32>::slot(IVec3::new(-7, 1, 2));
        mask[n / 64] |= 1 << (n % 64);
        let leaf = Leaf {
            origin: IVec3::new(-8, 0, 0),
            values,
            value_mask: mask,
        };
        let tiles = vec![
            Tile {
                origin: IVec3::new(0, 0, 0),
                level: 3,
                value: 1.0,
                active: true,
            },
            Tile {
                origin: IVec3::new(128, 0, 0),
                level: 2,
                value: 2.0,
                active: false,
            },
        ];
        let t = Tree::new(-1.0, vec![leaf], tiles).unwrap();
        assert_eq!(t.probe(IVec3::new(-7, 1, 2)), (5.0, true));
        assert_eq!(t.probe(IVec3::new(-8, 0, 0)), (0.0, false));
        assert_eq!(t.probe(IVec3::new(130, 5, 5)), (2.0, false));
        assert_eq!(t.probe(IVec3::new(4095, 4095, 4095)), (1.0, true));
        assert_eq!(t.probe(IVec3::new(4096, 0, 0)), (-1.0, false));
        assert_eq!(t.active_voxel_count(), 1 + 4096u64.pow(3));
        assert_eq!(t.active_bounds(), Some((IVec3::new(-7, 0, 0), IVec3::splat(4095))));
    }

    #[test]
    fn mask_bounds_match_the_bits() {
        // A small xorshift so the masks are irregular; sparse and dense masks both.
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for case in 0..2000 {
            let mut m = [0u64; 8];
            for w in &mut m {
                *w = match case % 4 {
                    0 => next() & next() & next() & next(),
                    1 => next(),
                    2 => 1 << (next() % 64),
                    _ => u64::MAX,
                } * (next() % 3 != 0) as u64;
            }
            let mut want: Option<(IVec3, IVec3)> = None;
            for n in 0..512 {
                if m[n / 64] >> (n % 64) & 1 != 0 {
                    let p = IVec3::new((n >> 6) as i32, (n >> 3 & 7) as i32, (n & 7) as i32);
                    want = Some(want.map_or((p, p), |(a, b)| (a.min(p), b.max(p))));
                }
            }
            assert_eq!(mask_bounds(&m), want, "{m:x?}");
        }
    }

    #[test]
    fn active_voxels_build_leaves() {
        let pts = [
            (IVec3::new(-1, 0, 0), 2.0f32),
            (IVec3::new(0, 0, 0), 3.0),
            (IVec3::new(7, 7, 7), 4.0),
        ];
        let t = Tree::from_active_voxels(0.5, pts);
        assert_eq!(t.leaves.len(), 2);
        for (p, v) in pts {
            assert_eq!(t.probe(p), (v, true));
        }
        assert_eq!(t.probe(IVec3::new(1, 0, 0)), (0.5, false));
        assert_eq!(t.active_voxel_count(), 3);
    }

    #[test]
    fn overlapping_or_misaligned_entries_are_refused() {
        let tile = |o: i32| Tile {
            origin: IVec3::new(o, 0, 0),
            level: 1,
            value: 1.0f32,
            active: true,
        };
        assert!(Tree::new(0.0, vec![], vec![tile(8), tile(8)]).is_err());
        assert!(Tree::new(0.0, vec![], vec![tile(4)]).is_err());
    }
}
