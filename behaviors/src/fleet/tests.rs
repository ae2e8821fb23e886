#![allow(clippy::unwrap_used, clippy::expect_used)]

use super::*;
use crate::test_rng::Rng;
use crate::tour;

/// Robots at `starts`, rooms at random points of a 40 m square with 0–120 s of work each.
fn random_problem(seed: u64, starts: &[(f64, f64)], rooms: usize) -> FleetProblem {
    let mut rng = Rng(seed);
    let mut points = starts.to_vec();
    let mut work = Vec::new();
    for _ in 0..rooms {
        points.push((rng.next() * 40.0, rng.next() * 40.0));
        work.push(rng.next() * 120.0);
    }
    let m = DistanceMatrix::from_fn(points.len(), |i, j| {
        (points[i].0 - points[j].0).hypot(points[i].1 - points[j].1)
    })
    .unwrap();
    FleetProblem::new(m, starts.len(), work, 0.5).unwrap()
}

/// The least makespan by trying every assignment and every order.
fn brute_force(p: &FleetProblem) -> f64 {
    fn best_order(p: &FleetProblem, r: usize, rooms: &mut Vec<usize>, k: usize, best: &mut f64) {
        if k == rooms.len() {
            *best = best.min(p.finish_s(r, rooms));
            return;
        }
        for i in k..rooms.len() {
            rooms.swap(k, i);
            best_order(p, r, rooms, k + 1, best);
            rooms.swap(k, i);
        }
    }
    let (n, k) = (p.rooms(), p.robots());
    let mut best = f64::INFINITY;
    for code in 0..k.pow(n as u32) {
        let mut shares = vec![Vec::new(); k];
        let mut c = code;
        for room in 0..n {
            shares[c % k].push(room);
            c /= k;
        }
        let span = shares
            .iter_mut()
            .enumerate()
            .map(|(r, rooms)| {
                if rooms.is_empty() {
                    return 0.0;
                }
                let mut t = f64::INFINITY;
                best_order(p, r, rooms, 0, &mut t);
                t
            })
            .fold(0.0, f64::max);
        best = best.min(span);
    }
    best
}

/// Every reachable room is in exactly one tour, and the figures match the tours.
fn check_consistent(p: &FleetProblem, a: &Allocation) {
    let mut seen = vec![0; p.rooms()];
    for (r, t) in a.tours.iter().enumerate() {
        for &room in &t.rooms {
            seen[room] += 1;
            assert!(
                p.reaches(r, room),
                "robot {r} got room {room} it cannot reach"
            );
        }
        if !t.rooms.is_empty() {
            assert!((t.finish_s - p.finish_s(r, &t.rooms)).abs() < 1e-9);
        }
    }
    for (room, &times) in seen.iter().enumerate() {
        let expected = usize::from(!a.unreachable.contains(&room));
        assert_eq!(times, expected, "room {room}");
    }
    let span = a.tours.iter().map(|t| t.finish_s).fold(0.0, f64::max);
    assert!((span - a.makespan_s).abs() < 1e-9);
}

#[test]
fn exact_equals_brute_force() {
    let starts: [&[(f64, f64)]; 3] = [
        &[(0.0, 0.0)],
        &[(0.0, 0.0), (40.0, 40.0)],
        &[(20.0, 0.0); 3],
    ];
    for seed in 0..12u64 {
        for s in starts {
            let rooms = 3 + (seed as usize % 4); // 3..=6
            let p = random_problem(seed, s, rooms);
            let a = allocate(&p, exact::MAX_ROOMS);
            assert_eq!(a.solver, FleetSolver::Exact);
            check_consistent(&p, &a);
            let bf = brute_force(&p);
            assert!(
                (a.makespan_s - bf).abs() < 1e-6,
                "seed {seed}, {} robots: {} vs {bf}",
                s.len(),
                a.makespan_s
            );
        }
    }
}

#[test]
fn auction_is_close_to_the_optimum() {
    // Measured: 1.064 at worst over these 20 instances.
    let mut worst: f64 = 1.0;
    for seed in 0..10u64 {
        for robots in [2usize, 3] {
            let starts = vec![(20.0, 20.0); robots];
            let p = random_problem(100 + seed, &starts, 9 + seed as usize % 4);
            let exact = allocate(&p, exact::MAX_ROOMS);
            let auction = allocate(&p, 0);
            assert_eq!(auction.solver, FleetSolver::Auction);
            check_consistent(&p, &auction);
            assert!(auction.makespan_s >= exact.makespan_s - 1e-6);
            worst = worst.max(auction.makespan_s / exact.makespan_s);
        }
    }
    assert!(
        worst <= 1.10,
        "auction makespan up to {worst:.3} × the optimum"
    );
}

#[test]
fn one_robot_is_the_single_robot_tour() {
    let p = random_problem(7, &[(0.0, 0.0)], 10);
    let a = allocate(&p, exact::MAX_ROOMS);
    let keep: Vec<usize> = (0..11).collect();
    let (t, _) = tour::solve(&p.matrix.select(&keep), 13);
    let work: f64 = p.work_s.iter().sum();
    assert!((a.makespan_s - (t.length / p.speed_mps + work)).abs() < 1e-6);
    assert_eq!(a.tours[0].rooms.len(), 10);
}

#[test]
fn three_robots_share_many_rooms_well() {
    let one = allocate(&random_problem(9, &[(20.0, 20.0)], 45), 0);
    let three = allocate(&random_problem(9, &[(20.0, 20.0); 3], 45), 0);
    let p3 = random_problem(9, &[(20.0, 20.0); 3], 45);
    check_consistent(&p3, &three);
    let ratio = three.makespan_s / one.makespan_s;
    // Measured: 0.348. The ideal is 1/3; each robot's own travel to and from its rooms costs a little more.
    assert!(
        ratio <= 0.40,
        "3 robots need {ratio:.3} × one robot's makespan"
    );
    assert!(three.tours.iter().all(|t| !t.rooms.is_empty()));
}

#[test]
fn unreachable_rooms_are_listed_and_reach_limits_respected() {
    // Robot 0 reaches rooms 0 and 1; robot 1 reaches rooms 1 and 2; nobody reaches room 3.
    let inf = f64::INFINITY;
    #[rustfmt::skip]
    let d = [
        // r0   r1   k0   k1   k2   k3
        [0.0, inf, 1.0, 2.0, inf, inf],
        [inf, 0.0, inf, 2.0, 1.0, inf],
        [1.0, inf, 0.0, 1.0, inf, inf],
        [2.0, 2.0, 1.0, 0.0, 1.0, inf],
        [inf, 1.0, inf, 1.0, 0.0, inf],
        [inf, inf, inf, inf, inf, 0.0],
    ];
    let m = DistanceMatrix::from_fn(6, |i, j| d[i][j]).unwrap();
    let p = FleetProblem::new(m, 2, vec![10.0; 4], 1.0).unwrap();
    for limit in [exact::MAX_ROOMS, 0] {
        let a = allocate(&p, limit);
        assert_eq!(a.unreachable, vec![3]);
        check_consistent(&p, &a);
        assert!(a.tours[0].rooms.contains(&0));
        assert!(a.tours[1].rooms.contains(&2));
        assert!(a.makespan_s.is_finite());
    }
}

#[test]
fn a_lost_robots_rooms_go_to_the_others() {
    // Three robots plan; robot 2 is lost before doing any room: the others re-auction its
    // rooms from where they stand (here: still at their starts, with their own rooms left).
    let starts = [(0.0, 0.0), (40.0, 0.0), (20.0, 40.0)];
    let p = random_problem(21, &starts, 20);
    let before = allocate(&p, 0);
    assert!(!before.tours[2].rooms.is_empty());
    let survivors = random_problem(21, &starts[..2], 20);
    let after = allocate(&survivors, 0);
    check_consistent(&survivors, &after);
    let covered: usize = after.tours.iter().map(|t| t.rooms.len()).sum();
    assert_eq!(covered, 20);
    assert!(after.makespan_s > before.makespan_s);
}

#[test]
fn same_problem_same_split() {
    let p = random_problem(5, &[(0.0, 0.0), (40.0, 40.0), (0.0, 40.0)], 30);
    assert_eq!(allocate(&p, 0), allocate(&p, 0));
}

#[test]
fn bad_problems_are_refused() {
    let m = DistanceMatrix::from_fn(3, |_, _| 1.0).unwrap();
    assert_eq!(
        FleetProblem::new(m.clone(), 0, vec![1.0; 3], 1.0),
        Err(FleetError::NoRobots)
    );
    assert!(matches!(
        FleetProblem::new(m.clone(), 1, vec![1.0; 3], 1.0),
        Err(FleetError::MatrixSize {
            robots: 1,
            rooms: 3,
            got: 3
        })
    ));
    assert!(matches!(
        FleetProblem::new(m.clone(), 1, vec![1.0, -1.0], 1.0),
        Err(FleetError::Work { room: 1, .. })
    ));
    assert_eq!(
        FleetProblem::new(m, 1, vec![1.0; 2], 0.0),
        Err(FleetError::Speed(0.0))
    );
}
