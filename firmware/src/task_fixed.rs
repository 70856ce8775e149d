//! The integer-only task of the fixed-point firmware (`fixed.rs`): the straight-line
//! reference of eq. (28) and a plant `eta' = J u'` with the manipulator's Jacobian at the
//! plant's start (a constant, in units of `2^-16`), stepped by forward Euler at the design's
//! 40 Hz, the controller `generated::firmware_line_fixed` applied every tick. No floating
//! point anywhere, so that the firmware runs on MCUs without an FPU; shared with the host
//! test (`tests/tests/firmware.rs`), which replays it bit for bit and checks every tick's
//! command against eq. (29) within the module's `ERROR_BOUND`.

use generated::firmware_line_fixed as ctl;

/// Control ticks.
pub const TICKS: usize = 300;
/// Control rate (Hz): the design's.
pub const RATE_HZ: i64 = 40;
/// The reference's start, `eta_r(0)` (nm).
pub const REFERENCE_START_NM: [i64; 3] = [60_000_000, 60_000_000, 30_000_000];
/// The plant's start (nm): 1 cm off the reference in x and y.
pub const PLANT_START_NM: [i64; 3] = [50_000_000, 50_000_000, 30_000_000];
/// `B_r r` of eq. (28) with `r = 1` (nm/s).
pub const REFERENCE_RATE_NM_S: [i64; 3] = [-500_000, -2_000_000, 1_750_000];
/// `J(eta)` at the plant's start, in units of `2^-16` (the test checks it against synth's
/// kinematics).
pub const PLANT_JACOBIAN_Q16: [[i64; 3]; 3] = [
    [144_274, 58_164, -168_859],
    [-119_879, -38_522, 191_980],
    [265_093, -346_235, 101_289],
];

/// Nanometres to position units, rounded towards zero.
pub fn units(nm: i64) -> i32 {
    // |nm| <= 2^31 and 2^POSITION_SHIFT <= 2^31: the product fits an i64.
    ((nm << ctl::POSITION_SHIFT) / 1_000_000_000) as i32
}

/// The reference at tick `k`, in position units.
pub fn reference(k: usize) -> [i32; 3] {
    let k = k as i64;
    [0, 1, 2].map(|i| units(REFERENCE_START_NM[i] + REFERENCE_RATE_NM_S[i] * k / RATE_HZ))
}

/// Runs [`TICKS`] ticks, calling `emit(k, eta, eta_r, u)` after computing tick `k`'s
/// command. `control` is the controller.
pub fn run(
    control: impl Fn(&[i32; 3], &[i32; 3]) -> [i32; 3],
    mut emit: impl FnMut(usize, &[i32; 3], &[i32; 3], &[i32; 3]),
) {
    let mut eta = PLANT_START_NM.map(units);
    // One tick moves eta by J u' / RATE_HZ: in position units, (J_q16 u) 2^(P - 16 - S) / RATE.
    let down = 16 + ctl::SPEED_SHIFT - ctl::POSITION_SHIFT;
    for k in 0..TICKS {
        let eta_r = reference(k);
        let u = control(&eta, &eta_r);
        emit(k, &eta, &eta_r, &u);
        for (e, row) in eta.iter_mut().zip(&PLANT_JACOBIAN_Q16) {
            let rate: i64 = row.iter().zip(&u).map(|(j, u)| j * i64::from(*u)).sum();
            let step = if down >= 0 {
                rate / (RATE_HZ << down)
            } else {
                (rate << -down) / RATE_HZ
            };
            *e += step as i32;
        }
    }
}
