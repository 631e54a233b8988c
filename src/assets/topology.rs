//! Welding positions by exact value, and the closed-surface test on welded triangles: shared by
//! the importers and `MeshData::is_closed_surface` (mesh.rs).

use rustc_hash::FxHashMap;

/// Each position's weld: the first position of exactly the same value (bits), so smooth normals
/// blend across duplicated positions (unwelded seams, as in the Utah teapot).
///
/// Most positions have no twin, so only the few that might are hashed exactly: every position
/// sets the bit of its hash in a bitmap about 16 times larger than the count, and only positions
/// whose bit was set more than once (a twin, or a rare hash collision) go into a map.
pub fn weld_positions(flat: &[f32]) -> Vec<u32> {
    let count = flat.len() / 3;
    let bits = |i: usize| [flat[3 * i].to_bits(), flat[3 * i + 1].to_bits(), flat[3 * i + 2].to_bits()];
    // A multiplicative mix of the bits; the bitmap takes the high half, which every input bit
    // reaches. (Hashing through `FxBuildHasher` made this three times slower.)
    let bit_of = |i: usize| {
        let [x, y, z] = bits(i);
        let h = (u64::from(x) | (u64::from(y) << 32)).wrapping_mul(0x9e37_79b9_7f4a_7c15)
            ^ u64::from(z).wrapping_mul(0xc2b2_ae3d_27d4_eb4f);
        let h = (h ^ (h >> 31)).wrapping_mul(0xff51_afd7_ed55_8ccd);
        (h >> 32) as usize & (map_bits(count) - 1)
    };
    let mut seen = vec![0u64; map_bits(count) / 64];
    let mut repeated = vec![0u64; map_bits(count) / 64];
    for i in 0..count {
        let bit = bit_of(i);
        let (word, mask) = (bit / 64, 1u64 << (bit % 64));
        repeated[word] |= seen[word] & mask;
        seen[word] |= mask;
    }
    drop(seen);
    let mut weld: Vec<u32> = (0..count as u32).collect();
    let mut first: FxHashMap<[u32; 3], u32> = FxHashMap::default();
    for (i, twin) in weld.iter_mut().enumerate() {
        let bit = bit_of(i);
        if repeated[bit / 64] & (1u64 << (bit % 64)) != 0 {
            *twin = *first.entry(bits(i)).or_insert(i as u32);
        }
    }
    weld
}

/// Bits in [`weld_positions`]' bitmap for `count` positions: about 16 per position (a power of
/// two, at most 2^32), so about 6 % of the positions are hashed exactly, and the bitmaps of a
/// million positions fit a core's cache.
fn map_bits(count: usize) -> usize {
    count.saturating_mul(16).next_power_of_two().clamp(64, 1 << 32)
}

/// Whether `triangles` triangles (their corners given by `welded`, as welded positions) enclose
/// a volume: every directed edge a -> b appears once, and so does b -> a. Each edge is filed
/// under its smaller end with its direction in the lowest bit, so a closed surface files every
/// edge there exactly twice, once each way, and each vertex's edges are checked alone.
pub fn closed_surface(triangles: usize, welded: impl Fn(usize) -> [u32; 3], vertex_count: usize) -> bool {
    if triangles == 0 || vertex_count >= (u32::MAX >> 1) as usize {
        return false;
    }
    let edges = |t: usize| {
        let [a, b, c] = welded(t);
        [(a, b), (b, c), (c, a)]
    };
    let mut row_start = vec![0u32; vertex_count + 1];
    for t in 0..triangles {
        for (from, to) in edges(t) {
            if from == to {
                return false;
            }
            row_start[from.min(to) as usize + 1] += 1;
        }
    }
    for v in 0..vertex_count {
        row_start[v + 1] += row_start[v];
    }
    let mut fill = row_start.clone();
    let mut filed = vec![0u32; triangles * 3];
    for t in 0..triangles {
        for (from, to) in edges(t) {
            let low = from.min(to) as usize;
            filed[fill[low] as usize] = (from.max(to) << 1) | u32::from(from > to);
            fill[low] += 1;
        }
    }
    drop(fill);
    // A closed surface's row holds each neighbour twice, `m << 1` and `m << 1 | 1`, and nothing
    // else: sorted, it pairs up with no pair repeated.
    let mut start = 0;
    for &end in &row_start[1..] {
        let row = &mut filed[start..end as usize];
        start = end as usize;
        let paired = match row.len() {
            0 => true,
            2 => row[0] >> 1 == row[1] >> 1 && row[0] != row[1],
            n if n % 2 == 1 => false,
            _ => {
                row.sort_unstable();
                row.chunks_exact(2).all(|pair| pair[0] & 1 == 0 && pair[1] == pair[0] | 1)
                    && row.chunks_exact(2).zip(row.chunks_exact(2).skip(1)).all(|(p, q)| p[0] != q[0])
            }
        };
        if !paired {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn twins_weld_to_the_first_and_signed_zeros_stay_apart() {
        let flat = [0.0, 1.0, 2.0, 5.0, 5.0, 5.0, 0.0, 1.0, 2.0, -0.0, 1.0, 2.0, 5.0, 5.0, 5.0];
        assert_eq!(weld_positions(&flat), [0, 1, 0, 3, 1]);
    }

    #[test]
    fn many_positions_weld_exactly() {
        // Enough positions for the bitmap's collisions to matter: every third is a twin.
        let mut flat = Vec::new();
        for i in 0..30_000 {
            let v = if i % 3 == 2 { (i - 1) as f32 } else { i as f32 };
            flat.extend([v, v * 0.5, -v]);
        }
        let weld = weld_positions(&flat);
        for (i, &w) in weld.iter().enumerate() {
            let expected = if i % 3 == 2 { i - 1 } else { i };
            assert_eq!(w as usize, expected, "position {i}");
        }
    }

    /// The closed test by its definition: every directed edge once, and its reverse once.
    fn closed_by_definition(triangles: &[[u32; 3]]) -> bool {
        let mut count: FxHashMap<(u32, u32), u32> = FxHashMap::default();
        for &[a, b, c] in triangles {
            for edge in [(a, b), (b, c), (c, a)] {
                *count.entry(edge).or_default() += 1;
            }
        }
        !triangles.is_empty() && count.iter().all(|(&(a, b), &n)| a != b && n == 1 && count.get(&(b, a)) == Some(&1))
    }

    #[test]
    fn the_closed_test_agrees_with_its_definition_on_short_and_long_rows() {
        // A double cone of `sides` sides: its two tips have rows of 2 * sides entries, so both the
        // entry-against-entry check and the sorted one are taken.
        let double_cone = |sides: u32| -> Vec<[u32; 3]> {
            let (top, bottom) = (sides, sides + 1);
            (0..sides).flat_map(|i| [[i, (i + 1) % sides, top], [(i + 1) % sides, i, bottom]]).collect()
        };
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut random = |below: usize| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % below as u64) as usize
        };
        for sides in [3, 5, 8, 9, 20, 40] {
            let closed = double_cone(sides);
            let vertices = sides as usize + 2;
            assert!(closed_surface(closed.len(), |t| closed[t], vertices), "{sides} sides");
            for _ in 0..200 {
                let mut mesh = closed.clone();
                let t = random(mesh.len());
                match random(4) {
                    0 => mesh[t].swap(0, 1),
                    1 => mesh.push(mesh[t]),
                    2 => drop(mesh.swap_remove(t)),
                    _ => mesh[t][random(3)] = random(vertices) as u32,
                }
                assert_eq!(
                    closed_surface(mesh.len(), |t| mesh[t], vertices),
                    closed_by_definition(&mesh),
                    "{sides} sides: {mesh:?}"
                );
            }
        }
    }

    #[test]
    fn the_closed_test_needs_every_edge_once_each_way() {
        let tetrahedron = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]];
        assert!(closed_surface(4, |t| tetrahedron[t], 4));
        let open = &tetrahedron[..3];
        assert!(!closed_surface(3, |t| open[t], 4));
        let twice: Vec<[u32; 3]> = tetrahedron.iter().chain(&tetrahedron).copied().collect();
        assert!(!closed_surface(8, |t| twice[t], 4), "each edge twice each way");
        let flipped = [[0, 1, 2], [0, 1, 3], [1, 2, 3], [2, 0, 3]];
        assert!(!closed_surface(4, |t| flipped[t], 4), "one face turned");
        let degenerate = [[0, 0, 1]];
        assert!(!closed_surface(1, |t| degenerate[t], 2));
    }
}
