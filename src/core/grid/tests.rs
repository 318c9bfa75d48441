//! The grid's rules: occupancy semantics, costs, moves, and what a map update takes over.

use super::derived::Derived;
use super::update::CellRect;
use super::*;
use crate::core::moves::NO_COMPONENT;

/// Pins that a grid taking over an older one's move table and labels answers as one that
/// built its own, after cells flipped both ways and after costs alone changed.
#[test]
fn an_inherited_move_table_and_labels_are_the_grids_own() {
    use crate::core::grid::change::MapChange;
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    // Rounds with flips whose labels followed the flips (not flooded again).
    let mut relabelled = 0;
    for (connectivity, density) in [
        (Connectivity::Four, 0.15),
        (Connectivity::Four, 0.4),
        (Connectivity::Eight, 0.15),
        (Connectivity::Eight, 0.3),
        (Connectivity::Eight, 0.45),
    ] {
        let (w, h) = (23u32, 14u32);
        let n = (w * h) as usize;
        let blocked: Vec<bool> = (0..n).map(|_| rng.random_bool(density)).collect();
        let values: Vec<u8> = (0..n).map(|_| rng.random_range(0..60)).collect();
        let mut old = Grid::from_blocked(w, h, blocked, connectivity)
            .unwrap()
            .with_costs(&values, 2.0)
            .unwrap();
        old.prepare();
        for round in 0..80 {
            let mut next = old.clone();
            let mut values: Vec<u8> = (0..n).map(|c| old.cost_value(CellId(c as u32))).collect();
            // Even rounds flip cells (border ones among them); odd ones change costs only.
            for _ in 0..rng.random_range(1..12) {
                let c = CellId(rng.random_range(0..n as u32));
                if round % 2 == 0 {
                    next.set_blocked(c, !next.is_blocked(c));
                } else {
                    values[c.index()] = rng.random_range(0..60);
                }
            }
            // Every fourth round a person-like blob, 2-4 cells square, comes or goes.
            if round % 4 == 0 {
                let (s, on) = (rng.random_range(2..5), rng.random_bool(0.5));
                let (x0, y0) = (rng.random_range(0..w), rng.random_range(0..h));
                for y in y0..(y0 + s).min(h) {
                    for x in x0..(x0 + s).min(w) {
                        next.set_blocked(CellId(y * w + x), on);
                    }
                }
            }
            let next = next.with_costs(&values, 2.0).unwrap();
            let change = MapChange::between(&old, &next).unwrap();
            next.inherit_derived(&old, &change);
            let own = Grid {
                derived: Derived::default(),
                ..next.clone()
            };
            for c in (0..n as u32).map(CellId) {
                for a in 0..connectivity.action_count() {
                    assert_eq!(
                        next.moves().get(c, a),
                        own.moves().get(c, a),
                        "round {round}"
                    );
                }
            }
            // The same partition of the free cells: the labels map one to one.
            let followed = next.derived.components.get().is_some();
            relabelled += usize::from(round % 2 == 0 && followed);
            next.connected(CellId(0), CellId(0));
            own.connected(CellId(0), CellId(0));
            let (mine, theirs) = (
                next.derived.components.get().unwrap(),
                own.derived.components.get().unwrap(),
            );
            let mut forward = std::collections::HashMap::new();
            let mut backward = std::collections::HashMap::new();
            for c in 0..n {
                let (m, t) = (mine[c], theirs[c]);
                assert_eq!(
                    m == NO_COMPONENT,
                    t == NO_COMPONENT,
                    "round {round} cell {c}"
                );
                if m != NO_COMPONENT {
                    assert_eq!(*forward.entry(m).or_insert(t), t, "round {round} cell {c}");
                    assert_eq!(*backward.entry(t).or_insert(m), m, "round {round} cell {c}");
                }
            }
            old = next;
        }
    }
    assert!(relabelled > 5, "{relabelled}");
}

/// Pins the move table to the grid's own rule, border and interior, both connectivities; and
/// the legal move between two cells found by its offset to the move whose target they are
/// (narrow maps, where two actions' offsets are the same number, among them).
#[test]
fn the_move_table_gives_can_moves_answer_for_every_move() {
    use crate::core::moves::{OFF_MAP, REFUSED};
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for (w, h) in [(1, 1), (1, 7), (7, 1), (2, 2), (9, 6), (31, 17)] {
        for connectivity in [Connectivity::Four, Connectivity::Eight] {
            for density in [0.0, 0.3, 0.7] {
                let blocked: Vec<bool> = (0..w * h).map(|_| rng.random_bool(density)).collect();
                let g = Grid::from_blocked(w, h, blocked, connectivity).unwrap();
                for c in (0..g.len() as u32).map(CellId) {
                    for a in 0..connectivity.action_count() {
                        let want = match g.target(c, a) {
                            None => OFF_MAP,
                            Some(_) => g.can_move(c, a).map_or(REFUSED, |n| n.0),
                        };
                        assert_eq!(g.moves().get(c, a), want, "{w}x{h} cell {c:?} action {a}");
                    }
                    for to in (0..g.len() as u32).map(CellId) {
                        let want =
                            (0..connectivity.action_count()).find(|&a| g.moves().get(c, a) == to.0);
                        assert_eq!(
                            g.moves().action_between(c, to),
                            want,
                            "{w}x{h} {c:?}->{to:?}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn thresholds_and_unknown_follow_occupancy_grid_semantics() {
    let data = [0, 64, 65, 100, -1];
    let g = Grid::from_occupancy(5, 1, &data, &GridParams::default()).unwrap();
    let blocked: Vec<bool> = (0..5).map(|i| g.is_blocked(CellId(i))).collect();
    assert_eq!(blocked, vec![false, false, true, true, true]);
    let p = GridParams {
        allow_unknown: true,
        ..GridParams::default()
    };
    let g = Grid::from_occupancy(5, 1, &data, &p).unwrap();
    assert!(!g.is_blocked(CellId(4)));
}

#[test]
fn wrong_data_length_is_rejected() {
    let err = Grid::from_occupancy(3, 3, &[0; 8], &GridParams::default()).unwrap_err();
    assert_eq!(
        err,
        GridError::DataLength {
            expected: 9,
            actual: 8
        }
    );
}

#[test]
fn inflation_blocks_a_disc_around_obstacles() {
    let mut data = vec![0i8; 49];
    data[3 * 7 + 3] = 100;
    let p = GridParams {
        robot_radius_cells: 1,
        ..GridParams::default()
    };
    let g = Grid::from_occupancy(7, 7, &data, &p).unwrap();
    assert_eq!(g.free_count(), 49 - 5);
    assert!(g.is_blocked(g.cell(Coord::new(3, 4)).unwrap()));
    assert!(!g.is_blocked(g.cell(Coord::new(4, 4)).unwrap()));
}

#[test]
fn diagonal_moves_do_not_cut_corners() {
    let mut blocked = vec![false; 4];
    blocked[1] = true; // (1,0)
    let g = Grid::from_blocked(2, 2, blocked, Connectivity::Eight).unwrap();
    let diag = Connectivity::Eight.action_of((1, 1)).unwrap();
    assert_eq!(g.can_move(CellId(0), diag), None);
    assert_eq!(g.can_move(CellId(0), 1), Some(CellId(2)));
}

/// Pins that a map update of the same shape hands on what learning keeps per grid: the
/// learning scratch moves to the new grid (a plan there allocates nothing map-sized), and the
/// move table answers as the new grid's own.
#[test]
fn a_map_update_hands_the_learning_scratch_and_the_move_table_on() {
    use crate::core::grid::change::MapChange;
    let (w, h) = (9u32, 7u32);
    let old = Grid::from_blocked(w, h, vec![false; (w * h) as usize], Connectivity::Eight).unwrap();
    old.prepare();
    old.put_scratch(vec![7u32; 3]);
    let mut next = old.clone();
    next.set_blocked(CellId(20), true);
    let change = MapChange::between(&old, &next).unwrap();
    next.succeed(&old, &change);
    assert_eq!(next.take_scratch::<Vec<u32>>(), Some(vec![7u32; 3]));
    assert_eq!(old.take_scratch::<Vec<u32>>(), None);
    let own = Grid {
        derived: Derived::default(),
        ..next.clone()
    };
    for c in (0..(w * h)).map(CellId) {
        for a in 0..8 {
            assert_eq!(next.moves().get(c, a), own.moves().get(c, a));
        }
    }
}

/// Pins that a patched grid is the grid built whole from the patched data, and its change the
/// whole comparison's, over random maps (costs, unknown cells, both thresholds) and patches
/// that raise and lower cells at once; and that what a rectangle cannot tell is refused.
#[test]
fn a_patched_grid_and_its_change_are_the_whole_rebuilds() {
    use crate::core::grid::change::MapChange;
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let value = |rng: &mut rand_chacha::ChaCha8Rng| -> i8 {
        match rng.random_range(0..10) {
            0 => -1,
            1 => 100,
            2..=4 => 0,
            _ => rng.random_range(1..100),
        }
    };
    let mut patched_rounds = 0;
    for round in 0..300 {
        let (w, h) = (rng.random_range(1..20u32), rng.random_range(1..20u32));
        let n = (w * h) as usize;
        let params = GridParams {
            occupied_threshold: if round % 2 == 0 { 65 } else { 99 },
            allow_unknown: round % 3 == 0,
            ..GridParams::robot()
        };
        let data: Vec<i8> = (0..n).map(|_| value(&mut rng)).collect();
        let old = Grid::from_occupancy(w, h, &data, &params).unwrap();
        let (x, y) = (rng.random_range(0..w), rng.random_range(0..h));
        let rect = CellRect {
            x,
            y,
            width: rng.random_range(1..=w - x),
            height: rng.random_range(1..=h - y),
        };
        let mut next_data = data.clone();
        for yy in rect.y..rect.y + rect.height {
            for xx in rect.x..rect.x + rect.width {
                if rng.random_bool(0.6) {
                    next_data[(yy * w + xx) as usize] = value(&mut rng);
                }
            }
        }
        let whole = Grid::from_occupancy(w, h, &next_data, &params).unwrap();
        let Some((patched, change)) = old.patched(&next_data, &params, rect).unwrap() else {
            // Refused only where costs came or went.
            assert_ne!(old.has_costs(), whole.has_costs(), "round {round}");
            continue;
        };
        patched_rounds += 1;
        assert_eq!(patched.has_costs(), whole.has_costs());
        for c in (0..n as u32).map(CellId) {
            assert_eq!(patched.is_blocked(c), whole.is_blocked(c), "round {round}");
            assert_eq!(
                patched.is_inscribed(c),
                whole.is_inscribed(c),
                "round {round}"
            );
            assert_eq!(
                patched.cost_factor(c),
                whole.cost_factor(c),
                "round {round}"
            );
        }
        assert_eq!(
            change,
            MapChange::between(&old, &whole).unwrap(),
            "round {round}"
        );
    }
    assert!(
        patched_rounds > 200,
        "{patched_rounds} of 300 rounds patched"
    );
    // Inflation reaches past the rectangle: refused.
    let params = GridParams {
        robot_radius_cells: 1,
        ..GridParams::robot()
    };
    let old = Grid::from_occupancy(3, 3, &[0; 9], &params).unwrap();
    let whole_rect = CellRect {
        x: 0,
        y: 0,
        width: 3,
        height: 3,
    };
    assert!(old.patched(&[0; 9], &params, whole_rect).unwrap().is_none());
    // A rectangle past the map: refused; a bad value in it: an error.
    let params = GridParams::robot();
    let old = Grid::from_occupancy(3, 3, &[0; 9], &params).unwrap();
    let past = CellRect { x: 2, ..whole_rect };
    assert!(old.patched(&[0; 9], &params, past).unwrap().is_none());
    let mut bad = [0i8; 9];
    bad[4] = 101;
    assert!(old.patched(&bad, &params, whole_rect).is_err());
}
