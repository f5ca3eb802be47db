//! The quality against an independent computation: every facet of the wrench hull found
//! by brute force (each six wrenches span a hyperplane; it is a facet's when every
//! wrench lies on one side), and hand-made grasps whose force closure is known.

use nalgebra::{DMatrix, Vector3};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use waldo_grasp::{contact_wrenches, epsilon_l1, quality, Contact, ContactModel, Grasp, GraspData, Wrench};

/// Brute force: (force closure, ε) from every supporting hyperplane through six wrenches.
fn brute_force(w: &[Wrench]) -> (bool, f64) {
    let n = w.len();
    let scale = w.iter().flat_map(|p| p.iter()).fold(0.0_f64, |m, v| m.max(v.abs()));
    let tol = 1e-9 * scale;
    let mut best = f64::INFINITY;
    let mut facets = 0;
    let mut idx = [0usize, 1, 2, 3, 4, 5];
    'subsets: loop {
        // The hyperplane's normal: the null space of the differences, the eigenvector of
        // DᵀD (an eigen-decomposition, not the elimination of the library) of the smallest
        // eigenvalue; six wrenches that span less than a hyperplane have two zero ones.
        let d = DMatrix::from_fn(5, 6, |r, c| w[idx[r + 1]][c] - w[idx[0]][c]);
        let eig = (d.transpose() * &d).symmetric_eigen();
        let mut order: Vec<usize> = (0..6).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[a].partial_cmp(&eig.eigenvalues[b]).unwrap());
        let largest = eig.eigenvalues[order[5]];
        if eig.eigenvalues[order[1]] > 1e-16 * largest {
            let u = eig.eigenvectors.column(order[0]).into_owned();
            let b: f64 = (0..6).map(|c| u[c] * w[idx[0]][c]).sum();
            let side = |p: &Wrench| (0..6).map(|c| u[c] * p[c]).sum::<f64>() - b;
            let (mut above, mut below) = (false, false);
            for p in w {
                let s = side(p);
                above |= s > tol;
                below |= s < -tol;
            }
            if !(above && below) {
                facets += 1;
                // The origin's side: inside when it is on the wrenches' side.
                let origin = -b;
                let inside = if above { origin > tol } else { origin < -tol };
                if !inside {
                    return (false, 0.0);
                }
                best = best.min(b.abs());
            }
        }
        // The next six-subset in lexicographic order.
        let mut i = 5;
        loop {
            if idx[i] < n - 6 + i {
                idx[i] += 1;
                for j in i + 1..6 {
                    idx[j] = idx[j - 1] + 1;
                }
                continue 'subsets;
            }
            if i == 0 {
                break 'subsets;
            }
            i -= 1;
        }
    }
    if facets == 0 {
        (false, 0.0)
    } else {
        (true, best)
    }
}

fn on_sphere(points: &[Vector3<f64>], mu: f64, edges: usize) -> Grasp {
    let contacts = points.iter().map(|p| Contact { point: *p, normal: -p.normalize() }).collect();
    let mut g = Grasp::new(contacts, mu);
    g.cone_edges = edges;
    g
}

fn random_grasp(rng: &mut ChaCha8Rng, k: usize, edges: usize) -> Grasp {
    let pts: Vec<Vector3<f64>> = (0..k)
        .map(|_| {
            let v = Vector3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0));
            v.normalize() * rng.gen_range(15.0..40.0)
        })
        .collect();
    let mut g = on_sphere(&pts, rng.gen_range(0.2..1.0), edges);
    // Normals tilted off the centre direction, as on a surface that is not a sphere.
    for c in &mut g.contacts {
        let tilt = Vector3::new(rng.gen_range(-0.3..0.3), rng.gen_range(-0.3..0.3), rng.gen_range(-0.3..0.3));
        c.normal = (c.normal + tilt).normalize();
    }
    g
}

#[test]
fn equals_the_brute_force_hull_to_1e_9() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut data = GraspData::new();
    let (mut closed, mut open) = (0, 0);
    for case in 0..40 {
        let (k, m) = if case % 4 == 0 { (4, 4) } else { (3, 4 + case % 3) };
        let g = random_grasp(&mut rng, k, m);
        let mut w = Vec::new();
        contact_wrenches(&g, &mut w);
        let (fc_bf, eps_bf) = brute_force(&w);
        let (fc, eps) = epsilon_l1(&g, &mut data).unwrap();
        assert_eq!(fc, fc_bf, "case {case}: {eps} vs {eps_bf}");
        assert!((eps - eps_bf).abs() <= 1e-9, "case {case}: {eps} vs {eps_bf}");
        if fc {
            closed += 1;
        } else {
            open += 1;
        }
    }
    // The random grasps test both answers.
    assert!(closed >= 5 && open >= 5, "{closed} closed, {open} open");
}

#[test]
fn a_four_finger_grasp_with_eight_edges_equals_the_brute_force_hull() {
    let g = on_sphere(
        &[
            Vector3::new(30.0, 0.0, 0.0),
            Vector3::new(-15.0, 25.0, 5.0),
            Vector3::new(-15.0, -20.0, 15.0),
            Vector3::new(-5.0, 0.0, -29.0),
        ],
        0.5,
        8,
    );
    let mut w = Vec::new();
    contact_wrenches(&g, &mut w);
    let (fc_bf, eps_bf) = brute_force(&w);
    let q = quality(&g, &mut GraspData::new()).unwrap();
    assert!(fc_bf && q.force_closure);
    assert!((q.epsilon_l1 - eps_bf).abs() <= 1e-9, "{} vs {eps_bf}", q.epsilon_l1);
}

/// Four contacts with eight edges each, as the benchmark's grasps: 32 wrenches, every one
/// of their 906,192 six-subsets tried by the brute force. Random grasps in force closure
/// and not, and near-degenerate ones: four fingers in a plane (two antipodal pairs) lifted
/// off it by 10⁻⁶ mm, a tetrahedral grasp with little friction (μ = 0.05), and a grasp
/// whose fourth finger nearly repeats the first (10⁻⁷ mm and rad apart).
#[test]
fn four_contacts_with_eight_edges_equal_the_brute_force_hull() {
    let mut rng = ChaCha8Rng::seed_from_u64(41);
    let mut grasps = Vec::new();
    let (mut closed, mut open) = (0, 0);
    let mut data = GraspData::new();
    while closed < 3 || open < 1 {
        let g = random_grasp(&mut rng, 4, 8);
        let fc = epsilon_l1(&g, &mut data).unwrap().0;
        if (fc && closed < 3) || (!fc && open < 1) {
            if fc {
                closed += 1;
            } else {
                open += 1;
            }
            grasps.push(g);
        }
    }
    let d = 1e-6;
    grasps.push(on_sphere(
        &[
            Vector3::new(20.0, 0.0, d),
            Vector3::new(-20.0, 0.0, -d),
            Vector3::new(0.0, 20.0, d),
            Vector3::new(0.0, -20.0, 0.0),
        ],
        0.3,
        8,
    ));
    let tetra = [
        Vector3::new(1.0, 1.0, 1.0),
        Vector3::new(1.0, -1.0, -1.0),
        Vector3::new(-1.0, 1.0, -1.0),
        Vector3::new(-1.0, -1.0, 1.0),
    ];
    grasps.push(on_sphere(&tetra.map(|v| v * 12.0), 0.05, 8));
    let mut near_repeat = random_grasp(&mut rng, 3, 8);
    let mut c = near_repeat.contacts[0];
    c.point += Vector3::new(1e-7, 0.0, 0.0);
    c.normal = (c.normal + Vector3::new(0.0, 1e-7, 0.0)).normalize();
    near_repeat.contacts.push(c);
    grasps.push(near_repeat);
    for (case, g) in grasps.iter().enumerate() {
        let mut w = Vec::new();
        contact_wrenches(g, &mut w);
        assert_eq!(w.len(), 32);
        let (fc_bf, eps_bf) = brute_force(&w);
        let (fc, eps) = epsilon_l1(g, &mut data).unwrap();
        let q = quality(g, &mut data).unwrap();
        assert_eq!((fc, q.force_closure), (fc_bf, fc_bf), "case {case}: {eps} vs {eps_bf}");
        assert!((eps - eps_bf).abs() <= 1e-9 && q.epsilon_l1 == eps, "case {case}: {eps} {} vs {eps_bf}", q.epsilon_l1);
    }
}

/// Three fingertips on a 25 mm sphere as a robot hand holds it (μ = 1, 8 edges), where
/// the phase-1 simplex once pivoted on an element of 1e-11 and called the grasp open at
/// these positions while a nanometre away it was closed: both now equal the brute force.
#[test]
fn a_grasp_that_a_tiny_pivot_once_opened_equals_the_brute_force_hull() {
    let base = [
        Vector3::new(-21.55389002599756, 8.765740137578078, 9.142845541075296),
        Vector3::new(22.98836299681362, 4.064705151343546, 8.945017538243427),
        Vector3::new(20.856549206777473, 3.2926230826023613, -13.385177937610159),
    ];
    let mut data = GraspData::new();
    for shift in [0.0, 1e-9, 1e-6, 1e-3] {
        let p = base.map(|p| p + Vector3::new(shift, 0.0, -shift));
        let g = on_sphere(&p, 1.0, 8);
        let mut w = Vec::new();
        contact_wrenches(&g, &mut w);
        let (fc_bf, eps_bf) = brute_force(&w);
        let (fc, eps) = epsilon_l1(&g, &mut data).unwrap();
        assert!(fc_bf && fc, "shift {shift}: {fc} {eps} vs {fc_bf} {eps_bf}");
        assert!((eps - eps_bf).abs() <= 1e-9, "shift {shift}: {eps} vs {eps_bf}");
    }
}

#[test]
fn known_grasps() {
    let mut data = GraspData::new();
    // Two antipodal fingers: no torque about the line between them.
    let antipodal = on_sphere(&[Vector3::new(20.0, 0.0, 0.0), Vector3::new(-20.0, 0.0, 0.0)], 0.8, 8);
    assert_eq!(
        quality(&antipodal, &mut data).unwrap(),
        waldo_grasp::Quality { force_closure: false, epsilon_l1: 0.0, epsilon_linf: 0.0 }
    );
    // Three collinear contacts: the same.
    let contacts = [-20.0, 0.0, 20.0]
        .iter()
        .zip([Vector3::x(), Vector3::y(), -Vector3::x()])
        .map(|(x, n)| Contact { point: Vector3::new(*x, 0.0, 0.0), normal: n })
        .collect();
    assert!(!quality(&Grasp::new(contacts, 0.5), &mut data).unwrap().force_closure);
    // Three at 120° with friction hold; without it they cannot resist a twist.
    let ring: Vec<Vector3<f64>> = (0..3)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 3.0;
            Vector3::new(20.0 * a.cos(), 20.0 * a.sin(), 0.0)
        })
        .collect();
    let q = quality(&on_sphere(&ring, 0.5, 8), &mut data).unwrap();
    assert!(q.force_closure && q.epsilon_l1 > 0.01, "{q:?}");
    assert!(!quality(&on_sphere(&ring, 0.0, 8), &mut data).unwrap().force_closure);
    // All on one side: pushing only one way.
    let one_side = on_sphere(
        &[Vector3::new(20.0, 1.0, 0.0), Vector3::new(20.0, -1.0, 3.0), Vector3::new(19.0, 0.0, -4.0)],
        0.5,
        8,
    );
    assert!(!quality(&one_side, &mut data).unwrap().force_closure);
    // Two antipodal soft fingers resist the twist that point contacts cannot.
    let mut soft = antipodal.clone();
    soft.model = ContactModel::SoftFinger { torsion_mm: 3.0 };
    assert!(quality(&soft, &mut data).unwrap().force_closure);
}

/// ε_L∞ is a support-function bound: no direction's support is below it, and along
/// sampled directions the smallest support comes close to it from above.
#[test]
fn epsilon_linf_is_bounded_by_every_support() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut data = GraspData::new();
    let mut checked = 0;
    for _ in 0..20 {
        let g = random_grasp(&mut rng, 4, 6);
        let q = quality(&g, &mut data).unwrap();
        if !q.force_closure {
            continue;
        }
        checked += 1;
        let w = data.wrenches().to_vec();
        let k = g.contacts.len();
        assert!(q.epsilon_linf >= q.epsilon_l1 - 1e-12 && q.epsilon_linf <= k as f64 * q.epsilon_l1 + 1e-9, "{q:?}");
        for _ in 0..20_000 {
            let mut u = [0.0; 6];
            for x in &mut u {
                *x = rng.gen_range(-1.0..1.0);
            }
            let n = u.iter().map(|x| x * x).sum::<f64>().sqrt();
            let h: f64 = w
                .chunks_exact(6)
                .map(|c| c.iter().map(|p| (0..6).map(|i| u[i] / n * p[i]).sum::<f64>()).fold(0.0, f64::max))
                .sum();
            assert!(h >= q.epsilon_linf - 1e-9, "{h} < {}", q.epsilon_linf);
        }
    }
    assert!(checked >= 5);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Random four-contact grasps, as drawn or made nearly degenerate: the fourth contact
    /// a nudge of 10⁻ᵏ (mm and rad) from the first, or every contact pressed to within
    /// 10⁻ᵏ of one plane through the centre. Four edges a cone, for a quick brute force.
    /// Where the two disagree on force closure the grasp is on its boundary (both ε ≈ 0).
    #[test]
    fn near_degenerate_grasps_equal_the_brute_force_hull(seed in 0u64..1_000_000, mode in 0usize..3, k in 3i32..10) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let drawn = random_grasp(&mut rng, 4, 4);
        let t = 10f64.powi(-k);
        let mut contacts = drawn.contacts.clone();
        match mode {
            0 => {}
            1 => {
                let mut c = contacts[0];
                c.point += Vector3::new(t, -t, t);
                c.normal = (c.normal + Vector3::new(t, 0.0, -t)).normalize();
                contacts[3] = c;
            }
            _ => {
                for c in &mut contacts {
                    c.point.z *= t;
                }
            }
        }
        let mut g = Grasp::new(contacts, drawn.friction);
        g.cone_edges = 4;
        let mut w = Vec::new();
        contact_wrenches(&g, &mut w);
        let (fc_bf, eps_bf) = brute_force(&w);
        let mut data = GraspData::new();
        let (fc, eps) = epsilon_l1(&g, &mut data).unwrap();
        if fc != fc_bf {
            prop_assert!(eps.max(eps_bf) <= 1e-8, "mode {} k {}: {} {} vs {} {}", mode, k, fc, eps, fc_bf, eps_bf);
        }
        prop_assert!((eps - eps_bf).abs() <= 1e-9, "mode {} k {}: {} vs {}", mode, k, eps, eps_bf);
    }

    /// Moving the whole grasp (its origin with it) or scaling it (with the torque scale)
    /// leaves the quality as it was; more friction never lowers it; another contact never
    /// lowers it.
    #[test]
    fn invariants(seed in 0u64..1_000_000, shift in prop::array::uniform3(-100.0f64..100.0), s in 0.1f64..10.0) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let g = random_grasp(&mut rng, 4, 6);
        let mut data = GraspData::new();
        let (fc, e) = epsilon_l1(&g, &mut data).unwrap();

        let mut moved = g.clone();
        let t = Vector3::from(shift);
        for c in &mut moved.contacts { c.point += t; }
        moved.origin += t;
        let (fc2, e2) = epsilon_l1(&moved, &mut data).unwrap();
        prop_assert_eq!(fc, fc2);
        prop_assert!((e - e2).abs() < 1e-9);

        let mut scaled = g.clone();
        for c in &mut scaled.contacts { c.point *= s; }
        scaled.origin *= s;
        scaled.torque_scale *= s;
        let (_, e3) = epsilon_l1(&scaled, &mut data).unwrap();
        prop_assert!((e - e3).abs() < 1e-9);

        let mut grippier = g.clone();
        grippier.friction *= 1.5;
        let (_, e4) = epsilon_l1(&grippier, &mut data).unwrap();
        prop_assert!(e4 >= e - 1e-12, "{} < {}", e4, e);

        let mut more = g.clone();
        let extra = Vector3::new(rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)).normalize() * 25.0;
        more.contacts.push(Contact { point: extra, normal: -extra.normalize() });
        let (_, e5) = epsilon_l1(&more, &mut data).unwrap();
        prop_assert!(e5 >= e - 1e-12, "{} < {}", e5, e);
    }
}
