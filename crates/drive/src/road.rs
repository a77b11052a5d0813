//! Road surfaces: the vertical road velocity under each tyre.
//!
//! A road is a pair of elevation profiles `z(s)` along the distance `s`
//! \[m\], one per wheel track (left, right). A tyre at distance `s` moving at
//! forward speed `U` sees the vertical road velocity `U dz/ds (s)` \[m/s, up\].
//! Because the profile is a function of distance, a rear wheel, which runs
//! on the same track a wheelbase `L` behind the front one, sees the front
//! wheel's input delayed by `L / U`, and the road does not depend on the
//! time step.
//!
//! The random road is a sum of `N` sinusoids with random phases, an exact
//! sample of the ISO 8608 displacement spectrum
//! `Gd(n) = Gd(n0) (n / n0)^(-w)`, `n0 = 0.1` cycles/m, between `n_min` and
//! `n_max` (log-spaced components). Its slope is tabulated on a fine
//! spatial grid and interpolated linearly, so evaluation in the inner loop
//! costs two table reads; outside the grid the exact sum is evaluated. The
//! table is filled in blocks of 1024 points when the car first reaches
//! them: the short waves are summed on the fine grid, the long ones on
//! grids 2, 4, ..., 256 times coarser and interpolated onto it (a dyadic
//! pyramid of four-point interpolations, at 21 or more points a
//! wavelength: within 2e-4 of each wave's exact slope), which costs under
//! half of summing every wave at every point.

use std::sync::OnceLock;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

use bondsim_sim::error::{ParamError, positive};

/// The reference spatial frequency of ISO 8608 \[cycles/m\].
pub const ISO_N0: f64 = 0.1;

/// ISO 8608 road class; the displacement PSD at `n0` is the geometric mean
/// of the class's range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum IsoClass {
    /// Very good, Gd(n0) = 16e-6 m^3.
    A,
    /// Good, 64e-6 m^3.
    B,
    /// Average, 256e-6 m^3.
    C,
    /// Poor, 1024e-6 m^3.
    D,
    /// Very poor, 4096e-6 m^3.
    E,
    /// 16384e-6 m^3.
    F,
    /// 65536e-6 m^3.
    G,
    /// 262144e-6 m^3.
    H,
}

impl IsoClass {
    /// Gd(n0) \[m^3\] of the class.
    pub fn gd0(self) -> f64 {
        let k = self as i32; // A = 0
        16e-6 * 4f64.powi(k)
    }
}

/// How rough the random road is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Roughness {
    /// An ISO 8608 class.
    Iso(IsoClass),
    /// The displacement PSD at `n0`, Gd(n0) \[m^3\]; > 0.
    Gd0(f64),
    /// The spectrum shape of ISO 8608 scaled so that the RMS road velocity
    /// at `speed` \[m/s\] is `rms` \[m/s\].
    RmsVelocity {
        /// Target RMS vertical road velocity \[m/s\]; > 0.
        rms: f64,
        /// Forward speed at which the target holds \[m/s\]; > 0.
        speed: f64,
    },
}

/// Settings of the random road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RandomRoadParams {
    /// Seed of the phases. Same seed, same road bit for bit; a different
    /// seed gives a different road.
    pub seed: u64,
    /// Roughness level. Default ISO class C (average road).
    pub roughness: Roughness,
    /// Waviness `w` of the PSD \[-\]. Default 2 (ISO 8608). Larger: more
    /// long-wave content relative to short waves.
    pub waviness: f64,
    /// Lowest spatial frequency \[cycles/m\]. Default 0.011 (90 m waves, the
    /// ISO 8608 range). Smaller adds long waves that mostly heave the car.
    pub n_min: f64,
    /// Highest spatial frequency \[cycles/m\]. Default 2.83 (0.35 m waves, the
    /// ISO 8608 range). With w = 2 the road velocity spectrum is flat, so
    /// the RMS velocity grows as `sqrt(n_max)`; larger values excite wheel
    /// hop at low speed.
    pub n_max: f64,
    /// Number of sinusoids \[-\]. Default 256. Too few: a visibly periodic,
    /// non-Gaussian road; the set-up cost grows in proportion.
    pub components: usize,
    /// Correlation coefficient between the left and right tracks \[-\], in
    /// \[-1, 1\]. Default 0 (independent tracks). 1 gives identical tracks
    /// (pure heave and pitch, no roll input).
    pub correlation: f64,
    /// Spacing of the slope table \[m\]. Default 0.01. Must not exceed
    /// `1 / (8 n_max)`; the linear-interpolation error grows with its
    /// square, the memory as its inverse.
    pub grid_spacing: f64,
}

impl Default for RandomRoadParams {
    fn default() -> Self {
        Self {
            seed: 0,
            roughness: Roughness::Iso(IsoClass::C),
            waviness: 2.0,
            n_min: 0.011,
            n_max: 2.83,
            components: 256,
            correlation: 0.0,
            grid_spacing: 0.01,
        }
    }
}

impl RandomRoadParams {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), ParamError> {
        match self.roughness {
            Roughness::Iso(_) => {}
            Roughness::Gd0(g) => {
                positive("gd0", g)?;
            }
            Roughness::RmsVelocity { rms, speed } => {
                positive("rms_velocity", rms)?;
                positive("rms_speed", speed)?;
            }
        }
        positive("waviness", self.waviness)?;
        positive("n_min", self.n_min)?;
        positive("n_max", self.n_max)?;
        if self.n_max <= self.n_min {
            return Err(ParamError::new(
                "n_max",
                "a spatial frequency above n_min",
                self.n_max,
            ));
        }
        if self.components == 0 || self.components > 100_000 {
            return Err(ParamError::new(
                "components",
                "an integer in 1..=100000",
                self.components,
            ));
        }
        if !(-1.0..=1.0).contains(&self.correlation) {
            return Err(ParamError::new(
                "correlation",
                "a number in [-1, 1]",
                self.correlation,
            ));
        }
        positive("grid_spacing", self.grid_spacing)?;
        if self.grid_spacing > 1.0 / (8.0 * self.n_max) {
            return Err(ParamError::new(
                "grid_spacing",
                "at most 1 / (8 n_max) m",
                self.grid_spacing,
            ));
        }
        Ok(())
    }
}

/// A wheel track.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Track {
    /// The left wheels' track.
    Left,
    /// The right wheels' track.
    Right,
}

/// One sinusoid of a profile: `amp cos(k s + phase)`, `k = 2 pi n`.
#[derive(Debug, Clone, Copy)]
struct Wave {
    amp: f64,
    k: f64,
    phase: f64,
}

/// A random road profile pair.
#[derive(Debug, Clone)]
struct RandomRoad {
    params: RandomRoadParams,
    /// Left track waves, then the right track's: the right track is
    /// `rho * left + sqrt(1 - rho^2) * independent`.
    left: Vec<Wave>,
    right: Vec<Wave>,
    s0: f64,
    ds: f64,
    /// `1 / ds` \[1/m\].
    inv_ds: f64,
    /// The last table interval's end, `n - 1`, in table points \[-\] (both
    /// tracks' tables have `n` points).
    u_end: f64,
    tab_left: Tabulation,
    tab_right: Tabulation,
    slope_left: SlopeTable,
    slope_right: SlopeTable,
    /// RMS of the slope \[-\].
    rms_slope: f64,
}

impl RandomRoad {
    /// The table interval `j` holding `s` \[m\] and the fraction `f` in
    /// `[0, 1)` of the way through it; `None` outside the table.
    #[inline]
    fn cell(&self, s: f64) -> Option<(usize, f64)> {
        let u = (s - self.s0) * self.inv_ds;
        if u >= 0.0 && u < self.u_end {
            // In range (`u_end` < 5e7), so the plain (non-saturating) i64
            // conversion is exact, and back to f64 it is `u` truncated,
            // one instruction each way.
            let j = u as i64;
            Some((j as usize, u - j as f64))
        } else {
            None
        }
    }

    /// Both tracks' exact slopes, off the table: out of line, so that the
    /// lookup inlines into its caller.
    #[cold]
    #[inline(never)]
    fn exact_slopes(&self, s: f64) -> [f64; 2] {
        [slope(&self.left, s), slope(&self.right, s)]
    }

    /// The linear interpolation in interval `j` at fraction `f`.
    #[inline]
    fn interpolate(&self, table: &SlopeTable, tab: &Tabulation, j: usize, f: f64) -> f64 {
        let (a, b) = table.pair(tab, self.s0, self.ds, j);
        a + f * (b - a)
    }
}

fn profile(waves: &[Wave], s: f64) -> f64 {
    waves
        .iter()
        .map(|w| w.amp * (w.k * s + w.phase).cos())
        .sum()
}

fn slope(waves: &[Wave], s: f64) -> f64 {
    waves
        .iter()
        .map(|w| -w.amp * w.k * (w.k * s + w.phase).sin())
        .sum()
}

/// Fine table points per block. Every level's grid divides it, so each
/// block starts on a grid point of every level.
const BLOCK: usize = 1024;

/// The coarsest level: its grid is `2^MAX_LEVEL` = 256 fine points.
const MAX_LEVEL: u32 = 8;

/// A wave goes to the coarsest level whose grid spacing `h` keeps
/// `k h <= KAPPA` \[rad\]: at 0.3 rad (21 points a wavelength) the
/// four-point interpolation onto the next finer grid is off by at most
/// `(k h)^4 (9/16) / 24 = 1.9e-4` of the wave's slope amplitude (halfway
/// between grid points, and the finer levels' interpolations add about
/// 1/16 of that each), some 20 times below the error of the linear
/// interpolation between fine points that every lookup makes at `n_max`.
const KAPPA: f64 = 0.3;

/// Waves rotated together: independent recurrences that the CPU overlaps
/// (one wave alone is a chain of dependent multiply-adds).
const LANES: usize = 8;

/// A wave as one level tabulates it: slope amplitude, phase, and the
/// phasor of one step of the level's grid.
#[derive(Debug, Clone, Copy)]
struct LevelWave {
    /// `amp k` \[-\].
    ak: f64,
    k: f64,
    phase: f64,
    /// `sin(k h)`, `cos(k h)` for the level's spacing `h`.
    sd: f64,
    cd: f64,
}

/// How one track's slope table is computed: a dyadic pyramid. Level `l`
/// is a grid `2^l` fine points apart holding the waves it resolves
/// (`k h <= KAPPA`) that no coarser level does; each level is the sum of
/// its own waves and the next coarser level interpolated onto it at the
/// midpoints (four-point, `(-1, 9, 9, -1) / 16`; its own points are
/// copied), down to the fine grid. ISO 8608 spans 8 octaves with as many
/// waves in each, so most waves are long and are summed at a fraction of
/// the fine points: the table costs about 45 % of summing every wave at
/// every point.
#[derive(Debug, Clone)]
struct Tabulation {
    /// `levels[l]`: the waves of level `l`, `0..=MAX_LEVEL`.
    levels: Vec<Vec<LevelWave>>,
    /// The coarsest level that holds a wave.
    top: usize,
}

impl Tabulation {
    fn new(waves: &[Wave], ds: f64) -> Self {
        let mut levels: Vec<Vec<LevelWave>> = vec![Vec::new(); MAX_LEVEL as usize + 1];
        for w in waves {
            let level = (1..=MAX_LEVEL)
                .rev()
                .find(|&l| w.k * ds * f64::from(1u32 << l) <= KAPPA)
                .unwrap_or(0) as usize;
            let h = ds * f64::from(1u32 << level);
            let (sd, cd) = (w.k * h).sin_cos();
            levels[level].push(LevelWave {
                ak: w.amp * w.k,
                k: w.k,
                phase: w.phase,
                sd,
                cd,
            });
        }
        let top = levels.iter().rposition(|l| !l.is_empty()).unwrap_or(0);
        Self { levels, top }
    }

    /// The slope at fine points `j0 ..= j0 + BLOCK` (`s = s0 + j ds`) into
    /// `out`, `j0` a multiple of `BLOCK`. Depends on nothing but `j0`, so
    /// a table filled in any order is the same bit for bit.
    fn block(&self, s0: f64, ds: f64, j0: usize, out: &mut [f64; BLOCK + 1]) {
        // The index range [lo, hi] each level needs, from the fine grid up:
        // a point of level l is interpolated from level l + 1's points
        // floor(i/2) - 1 ..= floor(i/2) + 2.
        let mut range = [(0i64, 0i64); MAX_LEVEL as usize + 1];
        range[0] = (j0 as i64, (j0 + BLOCK) as i64);
        for l in 1..=self.top {
            let (lo, hi) = range[l - 1];
            range[l] = (lo.div_euclid(2) - 1, hi.div_euclid(2) + 2);
        }
        // Two scratch grids, used in turn from the coarsest level down;
        // the fine level goes straight into `out`.
        let mut a = [0.0; BLOCK / 2 + 8];
        let mut b = [0.0; BLOCK / 2 + 8];
        for l in (0..=self.top).rev() {
            let (lo, hi) = range[l];
            let n = (hi - lo + 1) as usize;
            let in_a = (self.top - l).is_multiple_of(2);
            let (cur, prev): (&mut [f64], &[f64]) = match (l, in_a) {
                (0, true) => (&mut out[..], &b[..]),
                (0, false) => (&mut out[..], &a[..]),
                (_, true) => (&mut a[..n], &b[..]),
                (_, false) => (&mut b[..n], &a[..]),
            };
            let h = ds * f64::from(1u32 << l);
            rotate(&self.levels[l], s0 + lo as f64 * h, cur);
            if l < self.top {
                let plo = range[l + 1].0;
                for (i, v) in cur.iter_mut().enumerate() {
                    let idx = lo + i as i64;
                    let q = (idx.div_euclid(2) - plo) as usize;
                    *v += if idx.rem_euclid(2) == 0 {
                        prev[q]
                    } else {
                        (9.0 * (prev[q] + prev[q + 1]) - (prev[q - 1] + prev[q + 2])) / 16.0
                    };
                }
            }
        }
    }
}

/// `out[i] = sum over waves of -ak sin(k (anchor + i h) + phase)`, `h` the
/// waves' level spacing, by rotating each wave's phasor from its exact
/// value at `anchor`; each point's terms are subtracted in wave order.
///
/// On a CPU with AVX an AVX kernel with the same arithmetic (four lanes a
/// register instead of two, about half the instructions) is chosen at run
/// time. Both have only separate IEEE multiplications, additions and
/// subtractions (AVX, not FMA, is enabled: a fused multiply-add would
/// round once instead of twice), so both give the same bits (test
/// `avx_and_baseline_kernels_give_the_same_bits`).
fn rotate(waves: &[LevelWave], anchor: f64, out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX, the only feature `rotate_avx` enables.
        unsafe { rotate_avx(waves, anchor, out) };
        return;
    }
    rotate_kernel(waves, anchor, out);
}

/// [`rotate_kernel`] for AVX, four waves a register, with the same
/// operations in the same order: each wave's phasor follows the same
/// recurrence, each product `ak s` is one multiplication, and each point
/// subtracts its terms in wave order. Only the layout differs: four points
/// are stepped, their products transposed (wave by point), and the four
/// points' sums subtracted from together. Separate multiplications and
/// additions only (AVX, not FMA), so the bits equal the baseline kernel's.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn rotate_avx(waves: &[LevelWave], anchor: f64, out: &mut [f64]) {
    use std::arch::x86_64::{
        __m256d, _mm256_add_pd, _mm256_mul_pd, _mm256_permute2f128_pd, _mm256_sub_pd,
        _mm256_unpackhi_pd, _mm256_unpacklo_pd,
    };

    /// Four lanes from `x[..4]`.
    #[target_feature(enable = "avx")]
    #[inline]
    fn load(x: &[f64]) -> __m256d {
        let x: &[f64; 4] = x[..4].try_into().expect("four lanes");
        // SAFETY: `x` is four readable f64; unaligned loads are allowed.
        unsafe { std::arch::x86_64::_mm256_loadu_pd(x.as_ptr()) }
    }
    /// The four lanes of `v` into `x[..4]`.
    #[target_feature(enable = "avx")]
    #[inline]
    fn store(x: &mut [f64], v: __m256d) {
        let x: &mut [f64; 4] = (&mut x[..4]).try_into().expect("four lanes");
        // SAFETY: `x` is four writable f64; unaligned stores are allowed.
        unsafe { std::arch::x86_64::_mm256_storeu_pd(x.as_mut_ptr(), v) }
    }
    /// Rows `r[p]` (lanes: waves) to columns (lanes: points).
    #[target_feature(enable = "avx")]
    #[inline]
    fn transpose(r: [__m256d; 4]) -> [__m256d; 4] {
        let t0 = _mm256_unpacklo_pd(r[0], r[1]);
        let t1 = _mm256_unpackhi_pd(r[0], r[1]);
        let t2 = _mm256_unpacklo_pd(r[2], r[3]);
        let t3 = _mm256_unpackhi_pd(r[2], r[3]);
        [
            _mm256_permute2f128_pd::<0x20>(t0, t2),
            _mm256_permute2f128_pd::<0x20>(t1, t3),
            _mm256_permute2f128_pd::<0x31>(t0, t2),
            _mm256_permute2f128_pd::<0x31>(t1, t3),
        ]
    }

    // A group is two registers.
    const { assert!(LANES == 8) };
    out.fill(0.0);
    let mut chunks = waves.chunks_exact(LANES);
    for group in &mut chunks {
        let (ak, mut s, mut c, sd, cd) = group_phasors(group, anchor);
        // Waves 0..4 and 4..8 of the group.
        let (ak0, ak1) = (load(&ak[..4]), load(&ak[4..]));
        let (sd0, sd1) = (load(&sd[..4]), load(&sd[4..]));
        let (cd0, cd1) = (load(&cd[..4]), load(&cd[4..]));
        let (mut s0, mut s1) = (load(&s[..4]), load(&s[4..]));
        let (mut c0, mut c1) = (load(&c[..4]), load(&c[4..]));
        let mut quads = out.chunks_exact_mut(4);
        for q in &mut quads {
            let mut t0 = [s0; 4];
            let mut t1 = [s1; 4];
            for p in 0..4 {
                t0[p] = _mm256_mul_pd(ak0, s0);
                t1[p] = _mm256_mul_pd(ak1, s1);
                let n0 = _mm256_add_pd(_mm256_mul_pd(s0, cd0), _mm256_mul_pd(c0, sd0));
                let n1 = _mm256_add_pd(_mm256_mul_pd(s1, cd1), _mm256_mul_pd(c1, sd1));
                c0 = _mm256_sub_pd(_mm256_mul_pd(c0, cd0), _mm256_mul_pd(s0, sd0));
                c1 = _mm256_sub_pd(_mm256_mul_pd(c1, cd1), _mm256_mul_pd(s1, sd1));
                s0 = n0;
                s1 = n1;
            }
            // Written out: an iterator here is not unrolled and goes
            // through memory.
            let [u0, u1, u2, u3] = transpose(t0);
            let mut acc = _mm256_sub_pd(load(q), u0);
            acc = _mm256_sub_pd(acc, u1);
            acc = _mm256_sub_pd(acc, u2);
            acc = _mm256_sub_pd(acc, u3);
            let [u4, u5, u6, u7] = transpose(t1);
            acc = _mm256_sub_pd(acc, u4);
            acc = _mm256_sub_pd(acc, u5);
            acc = _mm256_sub_pd(acc, u6);
            acc = _mm256_sub_pd(acc, u7);
            store(q, acc);
        }
        // The last points (fewer than four) as the baseline kernel does.
        let rest = quads.into_remainder();
        if !rest.is_empty() {
            store(&mut s[..4], s0);
            store(&mut s[4..], s1);
            store(&mut c[..4], c0);
            store(&mut c[4..], c1);
            step_points(rest, &ak, &mut s, &mut c, &sd, &cd);
        }
    }
    rotate_rest(chunks.remainder(), anchor, out);
}

/// The body of [`rotate`], inlined into each target's copy.
#[inline(always)]
fn rotate_kernel(waves: &[LevelWave], anchor: f64, out: &mut [f64]) {
    out.fill(0.0);
    let mut chunks = waves.chunks_exact(LANES);
    for group in &mut chunks {
        let (ak, mut s, mut c, sd, cd) = group_phasors(group, anchor);
        step_points(out, &ak, &mut s, &mut c, &sd, &cd);
    }
    rotate_rest(chunks.remainder(), anchor, out);
}

/// One value per wave of a group.
type Lanes = [f64; LANES];

/// A group of [`LANES`] waves as lanes: amplitude times wavenumber `ak`,
/// each phasor `(s, c)` at `anchor` \[m\] and its step `(sd, cd)`.
#[inline(always)]
fn group_phasors(group: &[LevelWave], anchor: f64) -> (Lanes, Lanes, Lanes, Lanes, Lanes) {
    let mut ak = [0.0; LANES];
    let mut s = [0.0; LANES];
    let mut c = [0.0; LANES];
    let mut sd = [0.0; LANES];
    let mut cd = [0.0; LANES];
    for (i, w) in group.iter().enumerate() {
        ak[i] = w.ak;
        (sd[i], cd[i]) = (w.sd, w.cd);
        (s[i], c[i]) = (w.k * anchor + w.phase).sin_cos();
    }
    (ak, s, c, sd, cd)
}

/// Subtracts a group of [`LANES`] waves from each point of `out` in wave
/// order, stepping each wave's phasor `(s, c)` by its `(sd, cd)` after each
/// point: the baseline kernel's loop, and the AVX kernel's for its last
/// points.
#[inline(always)]
fn step_points(
    out: &mut [f64],
    ak: &[f64; LANES],
    s: &mut [f64; LANES],
    c: &mut [f64; LANES],
    sd: &[f64; LANES],
    cd: &[f64; LANES],
) {
    for v in out.iter_mut() {
        let mut acc = *v;
        for i in 0..LANES {
            acc -= ak[i] * s[i];
        }
        *v = acc;
        for i in 0..LANES {
            let s_new = s[i] * cd[i] + c[i] * sd[i];
            c[i] = c[i] * cd[i] - s[i] * sd[i];
            s[i] = s_new;
        }
    }
}

/// The waves after the last group of [`LANES`], one at a time.
#[inline(always)]
fn rotate_rest(waves: &[LevelWave], anchor: f64, out: &mut [f64]) {
    for w in waves {
        let (sd, cd) = (w.sd, w.cd);
        let (mut s, mut c) = (w.k * anchor + w.phase).sin_cos();
        for v in out.iter_mut() {
            *v -= w.ak * s;
            let s_new = s * cd + c * sd;
            c = c * cd - s * sd;
            s = s_new;
        }
    }
}

/// One block of a slope table: fine points `b BLOCK ..= b BLOCK + BLOCK`,
/// filled once, then read only. Not written at all until filled (a new
/// table costs one state word per block, not a cleared 8 KB each).
type Block = OnceLock<[f64; BLOCK + 1]>;

/// Block storage kept by a thread when its tables are dropped, for the
/// next table of the same size (the next run of a sweep, whose road has a
/// new seed but the same length): at most this many.
const SPARE_TABLES: usize = 4;

/// Largest table whose storage is kept, bytes: 16 MiB, about 2 million
/// points (20 km at the default 1 cm grid). A larger table is freed when
/// dropped, so a thread never holds more than 64 MiB of spare tables.
const SPARE_MAX_BYTES: usize = 16 << 20;

thread_local! {
    /// The dropped tables' block storage, emptied, by block count.
    static SPARE: std::cell::RefCell<Vec<Box<[Block]>>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The slope table of one track over `n` points from `s0` at spacing `ds`,
/// filled a block at a time when the car first needs it: a run pays only
/// for the road it drives over, not for the margin of the table. Each
/// block also holds the first point of the next, so an interpolation
/// reads one block. The storage is allocated with the road, so filling
/// allocates nothing; a dropped table's storage is kept by its thread for
/// the next table of its size ([`SPARE_TABLES`]), so the runs of a sweep
/// reuse memory already mapped instead of having the system map and clear
/// fresh pages every run (issue 9: 0.3 ms of system time a run).
#[derive(Debug, Clone)]
struct SlopeTable {
    /// Points in the table.
    n: usize,
    blocks: Box<[Block]>,
}

impl SlopeTable {
    fn new(n: usize) -> Self {
        let count = (n - 1).div_ceil(BLOCK);
        let spare = SPARE
            .try_with(|spare| {
                let mut spare = spare.borrow_mut();
                let i = spare.iter().position(|b| b.len() == count)?;
                Some(spare.swap_remove(i))
            })
            .ok()
            .flatten();
        let blocks = spare.unwrap_or_else(|| (0..count).map(|_| Block::new()).collect());
        Self { n, blocks }
    }

    /// Table values `j` and `j + 1`, `j + 1 < n`. The lookup of every
    /// evaluation of the vehicle: a filled block costs one flag load and
    /// two value loads; the fill is out of line.
    #[inline]
    fn pair(&self, tab: &Tabulation, s0: f64, ds: f64, j: usize) -> (f64, f64) {
        debug_assert!(j + 1 < self.n);
        let block = &self.blocks[j / BLOCK];
        let values = match block.get() {
            Some(values) => values,
            None => Self::fill(block, tab, s0, ds, j / BLOCK),
        };
        // `i + 1 <= BLOCK`: no bounds check.
        let i = j % BLOCK;
        (values[i], values[i + 1])
    }

    /// Fills block `b` unless another thread did (or does) so first.
    #[cold]
    #[inline(never)]
    fn fill<'a>(
        block: &'a Block,
        tab: &Tabulation,
        s0: f64,
        ds: f64,
        b: usize,
    ) -> &'a [f64; BLOCK + 1] {
        block.get_or_init(|| {
            let mut buf = [0.0; BLOCK + 1];
            tab.block(s0, ds, b * BLOCK, &mut buf);
            buf
        })
    }
}

impl Drop for SlopeTable {
    fn drop(&mut self) {
        let mut blocks = std::mem::take(&mut self.blocks);
        if blocks.is_empty() || std::mem::size_of_val(&*blocks) > SPARE_MAX_BYTES {
            return;
        }
        for block in blocks.iter_mut() {
            block.take();
        }
        // During thread exit the spare list may be gone: then the storage
        // is simply freed.
        let _ = SPARE.try_with(|spare| {
            if let Ok(mut spare) = spare.try_borrow_mut()
                && spare.len() < SPARE_TABLES
            {
                spare.push(blocks);
            }
        });
    }
}

/// The road under the car.
///
/// ```
/// use bondsim_drive::road::{RandomRoadParams, Road, Track};
/// let params = RandomRoadParams { seed: 3, ..Default::default() };
/// let road = Road::random(&params, -5.0, 200.0).unwrap();
/// let v = road.velocity(Track::Left, 10.0, 12.5);
/// assert!(v.is_finite());
/// assert!(road.rms_velocity(12.5) > 0.05);
/// assert_eq!(Road::smooth().velocity(Track::Right, 10.0, 12.5), 0.0);
/// ```
#[derive(Debug, Clone)]
pub struct Road {
    random: Option<RandomRoad>,
}

impl Road {
    /// A flat road: zero road velocity everywhere.
    pub fn smooth() -> Self {
        Self { random: None }
    }

    /// A random road tabulated for distances in `\[start, end\]` \[m\]
    /// (outside, the exact sum is evaluated, more slowly). The runner uses
    /// `start` = minus the rear overhang of the wheels and `end` = a bound
    /// on the distance the front wheels travel.
    pub fn random(params: &RandomRoadParams, start: f64, end: f64) -> Result<Self, ParamError> {
        params.validate()?;
        if !(start.is_finite() && end.is_finite() && end > start) {
            return Err(ParamError::new(
                "length",
                "a finite range with end > start",
                format!("[{start}, {end}]"),
            ));
        }
        let ds = params.grid_spacing;
        // Saturating: a huge road (a fuzzed speed of 1e300 m/s) is refused
        // below instead of overflowing.
        let n_pts = (((end - start) / ds).ceil() as usize).saturating_add(2);
        if n_pts > 50_000_000 {
            return Err(ParamError::new(
                "grid_spacing",
                "a grid of at most 5e7 points over the road length",
                ds,
            ));
        }
        let w = params.waviness;
        let gd = |gd0: f64, n: f64| gd0 * (n / ISO_N0).powf(-w);
        let nc = params.components;
        let ratio = params.n_max / params.n_min;
        // Unit-roughness spectrum (Gd(n0) = 1), scaled below.
        let mut unit = Vec::with_capacity(nc);
        for i in 0..nc {
            let lo = params.n_min * ratio.powf(i as f64 / nc as f64);
            let hi = params.n_min * ratio.powf((i + 1) as f64 / nc as f64);
            let n = (lo * hi).sqrt();
            let amp = (2.0 * gd(1.0, n) * (hi - lo)).sqrt();
            unit.push((amp, 2.0 * std::f64::consts::PI * n));
        }
        let unit_slope_var: f64 = unit.iter().map(|(a, k)| 0.5 * (a * k).powi(2)).sum();
        let gd0 = match params.roughness {
            Roughness::Iso(c) => c.gd0(),
            Roughness::Gd0(g) => g,
            Roughness::RmsVelocity { rms, speed } => (rms / speed).powi(2) / unit_slope_var,
        };
        let scale = gd0.sqrt();
        let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
        let tau = 2.0 * std::f64::consts::PI;
        let phases = |rng: &mut ChaCha8Rng| -> Vec<f64> {
            (0..nc).map(|_| rng.random_range(0.0..tau)).collect()
        };
        let ph_left = phases(&mut rng);
        let ph_indep = phases(&mut rng);
        let rho = params.correlation;
        let rho_c = (1.0 - rho * rho).max(0.0).sqrt();
        let mut left = Vec::with_capacity(nc);
        let mut right = Vec::with_capacity(2 * nc);
        for (i, &(a, k)) in unit.iter().enumerate() {
            left.push(Wave {
                amp: scale * a,
                k,
                phase: ph_left[i],
            });
        }
        for (i, &(a, k)) in unit.iter().enumerate() {
            if rho != 0.0 {
                right.push(Wave {
                    amp: rho * scale * a,
                    k,
                    phase: ph_left[i],
                });
            }
            if rho_c != 0.0 {
                right.push(Wave {
                    amp: rho_c * scale * a,
                    k,
                    phase: ph_indep[i],
                });
            }
        }
        let slope_left = SlopeTable::new(n_pts);
        let slope_right = SlopeTable::new(n_pts);
        Ok(Self {
            random: Some(RandomRoad {
                params: *params,
                tab_left: Tabulation::new(&left, ds),
                tab_right: Tabulation::new(&right, ds),
                left,
                right,
                s0: start,
                ds,
                inv_ds: 1.0 / ds,
                u_end: (n_pts - 1) as f64,
                slope_left,
                slope_right,
                rms_slope: (gd0 * unit_slope_var).sqrt(),
            }),
        })
    }

    /// True for the flat road.
    pub fn is_smooth(&self) -> bool {
        self.random.is_none()
    }

    /// The random road's settings, if any.
    pub fn params(&self) -> Option<&RandomRoadParams> {
        self.random.as_ref().map(|r| &r.params)
    }

    /// Elevation of the road \[m\] at distance `s` \[m\] on `track` (exact sum).
    pub fn height(&self, track: Track, s: f64) -> f64 {
        match &self.random {
            None => 0.0,
            Some(r) => match track {
                Track::Left => profile(&r.left, s),
                Track::Right => profile(&r.right, s),
            },
        }
    }

    /// Slope `dz/ds` \[-\] at distance `s` \[m\] on `track`: interpolated from
    /// the table inside it, exact outside. Allocation-free.
    pub fn slope(&self, track: Track, s: f64) -> f64 {
        let Some(r) = &self.random else {
            return 0.0;
        };
        let (table, tab, waves) = match track {
            Track::Left => (&r.slope_left, &r.tab_left, &r.left),
            Track::Right => (&r.slope_right, &r.tab_right, &r.right),
        };
        match r.cell(s) {
            Some((j, f)) => r.interpolate(table, tab, j, f),
            None => slope(waves, s),
        }
    }

    /// The slopes `dz/ds` \[-\] of the left and right tracks at the same
    /// distance `s` \[m\], bit for bit `[slope(Left, s), slope(Right, s)]`;
    /// a wheel pair (an axle) shares the index arithmetic. Allocation-free.
    // Always inlined: called, it returns the pair through memory, and the
    // caller's 16-byte reload of two 8-byte stores stalls.
    #[inline(always)]
    pub fn slopes(&self, s: f64) -> [f64; 2] {
        let Some(r) = &self.random else {
            return [0.0; 2];
        };
        match r.cell(s) {
            Some((j, f)) => [
                r.interpolate(&r.slope_left, &r.tab_left, j, f),
                r.interpolate(&r.slope_right, &r.tab_right, j, f),
            ],
            None => r.exact_slopes(s),
        }
    }

    /// Vertical road velocity \[m/s, up\] under a tyre at distance `s` \[m\] on
    /// `track` moving forward at `speed` \[m/s\].
    pub fn velocity(&self, track: Track, s: f64, speed: f64) -> f64 {
        speed * self.slope(track, s)
    }

    /// RMS vertical road velocity \[m/s\] seen by a wheel at forward speed
    /// `speed` \[m/s\], from the spectrum (the same on both tracks).
    pub fn rms_velocity(&self, speed: f64) -> f64 {
        self.random
            .as_ref()
            .map_or(0.0, |r| speed.abs() * r.rms_slope)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The exact slope at every point of the table, wave by wave.
    fn tabulate_exact(waves: &[Wave], s0: f64, ds: f64, n: usize) -> Vec<f64> {
        (0..n).map(|j| slope(waves, s0 + j as f64 * ds)).collect()
    }

    #[test]
    fn dropped_tables_storage_is_reused_and_gives_the_same_road() {
        let p = |seed| RandomRoadParams {
            seed,
            ..Default::default()
        };
        let (start, end) = (-3.0, 140.0);
        let sample = move |road: &Road| -> Vec<u64> {
            (0..14_000)
                .flat_map(|i| road.slopes(start + 0.01 * i as f64))
                .map(f64::to_bits)
                .collect()
        };
        // A first road, driven over and dropped: its storage is kept.
        let first = Road::random(&p(1), start, end).unwrap();
        let seen_first = sample(&first);
        let storage = first.random.as_ref().unwrap().slope_left.blocks.as_ptr();
        drop(first);
        // The next road of that length takes it, emptied: its values are
        // its own seed's, bit for bit those of a road on fresh storage
        // (another thread's, which has no spare).
        let second = Road::random(&p(2), start, end).unwrap();
        let r = second.random.as_ref().unwrap();
        let reused = [r.slope_left.blocks.as_ptr(), r.slope_right.blocks.as_ptr()];
        assert!(
            reused.contains(&storage),
            "the dropped table's storage was not reused"
        );
        assert!(r.slope_left.blocks.iter().all(|b| b.get().is_none()));
        let fresh = std::thread::spawn(move || sample(&Road::random(&p(2), start, end).unwrap()))
            .join()
            .unwrap();
        assert_eq!(sample(&second), fresh);
        assert_ne!(seen_first, fresh);
        // A clone keeps the filled blocks; dropping both keeps at most
        // SPARE_TABLES tables.
        let copy = second.clone();
        assert_eq!(sample(&copy), fresh);
        let many: Vec<Road> = (0..6)
            .map(|i| Road::random(&p(i), start, end).unwrap())
            .collect();
        drop(many);
        assert!(SPARE.with(|s| s.borrow().len()) <= SPARE_TABLES);
        // A table above SPARE_MAX_BYTES is freed, not kept.
        SPARE.with(|s| s.borrow_mut().clear());
        let long = Road::random(&p(9), 0.0, 25_000.0).unwrap();
        assert!(
            std::mem::size_of_val(&*long.random.as_ref().unwrap().slope_left.blocks)
                > SPARE_MAX_BYTES
        );
        drop(long);
        assert_eq!(SPARE.with(|s| s.borrow().len()), 0);
    }

    #[test]
    fn table_is_the_exact_slope_at_its_points_and_independent_of_order() {
        // Correlation 0.3 gives the right track 512 waves; 7 components
        // leave a remainder after the groups of eight.
        for (seed, rho, components) in [(1, 0.0, 256), (2, 0.3, 256), (3, -0.5, 7)] {
            let p = RandomRoadParams {
                seed,
                correlation: rho,
                components,
                ..Default::default()
            };
            let (start, end) = (-3.7, 61.3);
            let road = Road::random(&p, start, end).unwrap();
            let again = Road::random(&p, start, end).unwrap();
            let r = road.random.as_ref().unwrap();
            let ra = again.random.as_ref().unwrap();
            for (track, waves, table, tab, table_a) in [
                (
                    Track::Left,
                    &r.left,
                    &r.slope_left,
                    &r.tab_left,
                    &ra.slope_left,
                ),
                (
                    Track::Right,
                    &r.right,
                    &r.slope_right,
                    &r.tab_right,
                    &ra.slope_right,
                ),
            ] {
                let exact = tabulate_exact(waves, r.s0, r.ds, table.n);
                let mut worst: f64 = 0.0;
                // One road visited backwards, as a car reversing would,
                // the other forwards: the same bits.
                for j in (0..table.n - 1).rev() {
                    let (a, b) = table.pair(tab, r.s0, r.ds, j);
                    worst = worst
                        .max((a - exact[j]).abs())
                        .max((b - exact[j + 1]).abs());
                }
                for j in 0..table.n - 1 {
                    let x = table.pair(tab, r.s0, r.ds, j);
                    let y = table_a.pair(tab, r.s0, r.ds, j);
                    assert_eq!(
                        (x.0.to_bits(), x.1.to_bits()),
                        (y.0.to_bits(), y.1.to_bits())
                    );
                }
                // The linear interpolation between the points errs by up
                // to (2 pi n_max ds)^2 / 8 = 0.4 % of the shortest waves'
                // slope: ten times more than this.
                assert!(
                    worst < 4e-4 * r.rms_slope,
                    "{track:?}: {worst} against an RMS slope of {}",
                    r.rms_slope
                );
                // The interpolated slope uses the same table.
                let sq = start + 1234.5 * r.ds;
                let u = (sq - r.s0) * r.inv_ds;
                let jq = u as usize;
                let f = u - jq as f64;
                let (a, b) = table.pair(tab, r.s0, r.ds, jq);
                assert_eq!(road.slope(track, sq), a + f * (b - a));
            }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx_and_baseline_kernels_give_the_same_bits() {
        if !std::arch::is_x86_feature_detected!("avx") {
            eprintln!("no AVX on this CPU: only the baseline kernel runs");
            return;
        }
        // Every level of two roads (512 waves on the right track with a
        // correlation), so full groups of eight, remainders and the long
        // and short grids; 7 components leave only a remainder.
        for (seed, rho, components) in [(11, 0.4, 256), (12, 0.0, 7)] {
            let p = RandomRoadParams {
                seed,
                correlation: rho,
                components,
                ..Default::default()
            };
            let road = Road::random(&p, -3.0, 80.0).unwrap();
            let r = road.random.as_ref().unwrap();
            let mut compared = 0;
            for tab in [&r.tab_left, &r.tab_right] {
                for (l, waves) in tab.levels.iter().enumerate() {
                    for (anchor, n) in [(-3.0, 1025), (37.21, 518), (80.5, 3), (12.0, 4)] {
                        let mut base = vec![0.0; n];
                        let mut avx = vec![1.0; n];
                        rotate_kernel(waves, anchor, &mut base);
                        // SAFETY: the CPU has AVX (checked above).
                        unsafe { rotate_avx(waves, anchor, &mut avx) };
                        for (i, (x, y)) in base.iter().zip(&avx).enumerate() {
                            assert_eq!(x.to_bits(), y.to_bits(), "level {l}, point {i}");
                        }
                        compared += usize::from(!waves.is_empty()) * n;
                    }
                }
            }
            assert!(compared > 2000, "{compared}");
        }
    }

    #[test]
    fn both_tracks_at_once_are_each_track_alone() {
        let p = RandomRoadParams {
            seed: 9,
            correlation: 0.5,
            ..Default::default()
        };
        let (start, end) = (-2.5, 40.0);
        let road = Road::random(&p, start, end).unwrap();
        // Inside, at the table's ends and past them (exact sums).
        let mut points: Vec<f64> = (0..3000)
            .map(|j| start - 0.3 + j as f64 * 0.01471)
            .collect();
        points.extend([
            start,
            start + 1e-12,
            end,
            end + 0.015,
            end + 0.02,
            -1e300,
            1e300,
        ]);
        for s in points {
            let [l, r] = road.slopes(s);
            assert_eq!(l.to_bits(), road.slope(Track::Left, s).to_bits(), "s {s}");
            assert_eq!(r.to_bits(), road.slope(Track::Right, s).to_bits(), "s {s}");
        }
        assert_eq!(Road::smooth().slopes(3.0), [0.0, 0.0]);
    }

    #[test]
    fn waves_go_to_the_coarsest_grid_that_resolves_them() {
        let p = RandomRoadParams::default();
        let road = Road::random(&p, 0.0, 10.0).unwrap();
        let r = road.random.as_ref().unwrap();
        let levels = &r.tab_left.levels;
        let total: usize = levels.iter().map(Vec::len).sum();
        assert_eq!(total, 256);
        assert_eq!(r.tab_left.top, MAX_LEVEL as usize);
        for (l, waves) in levels.iter().enumerate() {
            let h = r.ds * f64::from(1u32 << l);
            for w in waves {
                if l > 0 {
                    assert!(w.k * h <= KAPPA, "level {l}");
                }
                // ... and not to a finer one than needed.
                if l < MAX_LEVEL as usize {
                    assert!(w.k * 2.0 * h > KAPPA, "level {l}");
                }
            }
        }
        // Most waves are long: the fine grid sums only the top few.
        assert!(levels[0].len() < 16, "{}", levels[0].len());
    }

    fn road(seed: u64, rho: f64) -> Road {
        let p = RandomRoadParams {
            seed,
            correlation: rho,
            ..Default::default()
        };
        Road::random(&p, -3.0, 400.0).unwrap()
    }

    fn rms_on_grid(road: &Road, track: Track, speed: f64) -> f64 {
        let n = 40_000;
        let ds = 400.0 / n as f64;
        let sum: f64 = (0..n)
            .map(|j| road.velocity(track, j as f64 * ds, speed).powi(2))
            .sum();
        (sum / n as f64).sqrt()
    }

    #[test]
    fn iso_classes_step_by_four() {
        assert_eq!(IsoClass::A.gd0(), 16e-6);
        assert_eq!(IsoClass::C.gd0(), 256e-6);
        assert!((IsoClass::H.gd0() - 262_144e-6).abs() < 1e-12);
    }

    #[test]
    fn rms_velocity_matches_the_profile() {
        let r = road(1, 0.0);
        for track in [Track::Left, Track::Right] {
            let measured = rms_on_grid(&r, track, 12.5);
            let reported = r.rms_velocity(12.5);
            assert!(
                (measured / reported - 1.0).abs() < 0.08,
                "{measured} vs {reported}"
            );
        }
        // Velocity scales with speed.
        assert!((r.rms_velocity(25.0) / r.rms_velocity(12.5) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn rms_target_is_met() {
        let p = RandomRoadParams {
            roughness: Roughness::RmsVelocity {
                rms: 0.15,
                speed: 12.5,
            },
            ..Default::default()
        };
        let r = Road::random(&p, 0.0, 10.0).unwrap();
        assert!((r.rms_velocity(12.5) - 0.15).abs() < 1e-12);
    }

    #[test]
    fn table_matches_exact_slope() {
        let r = road(2, 0.3);
        let rr = r.random.as_ref().unwrap();
        for j in 0..2000 {
            let s = -2.9 + j as f64 * 0.1237;
            let exact = slope(&rr.left, s);
            let interp = r.slope(Track::Left, s);
            assert!((exact - interp).abs() < 0.01 * rr.rms_slope, "s {s}");
            let exact = slope(&rr.right, s);
            assert!((exact - r.slope(Track::Right, s)).abs() < 0.01 * rr.rms_slope);
        }
        // Outside the table the exact sum is used.
        assert_eq!(r.slope(Track::Left, 1000.0), slope(&rr.left, 1000.0));
    }

    #[test]
    fn slope_is_derivative_of_height() {
        let r = road(4, 0.0);
        let h = 1e-5;
        for s in [0.3, 7.0, 55.5] {
            let fd = (r.height(Track::Left, s + h) - r.height(Track::Left, s - h)) / (2.0 * h);
            let rr = r.random.as_ref().unwrap();
            assert!((fd - slope(&rr.left, s)).abs() < 1e-6);
        }
    }

    #[test]
    fn seed_determinism() {
        let a = road(7, 0.0);
        let b = road(7, 0.0);
        let c = road(8, 0.0);
        let mut differs = false;
        for j in 0..500 {
            let s = j as f64 * 0.31;
            for t in [Track::Left, Track::Right] {
                assert_eq!(
                    a.velocity(t, s, 12.5).to_bits(),
                    b.velocity(t, s, 12.5).to_bits()
                );
                differs |= a.velocity(t, s, 12.5) != c.velocity(t, s, 12.5);
            }
        }
        assert!(differs);
    }

    #[test]
    fn track_correlation() {
        let corr = |r: &Road| {
            let n = 40_000;
            let (mut sl, mut sr, mut slr) = (0.0, 0.0, 0.0);
            for j in 0..n {
                let s = j as f64 * 0.01;
                let (a, b) = (r.slope(Track::Left, s), r.slope(Track::Right, s));
                sl += a * a;
                sr += b * b;
                slr += a * b;
            }
            slr / (sl * sr).sqrt()
        };
        assert!(corr(&road(5, 0.0)).abs() < 0.15);
        assert!((corr(&road(5, 1.0)) - 1.0).abs() < 1e-12);
        assert!((corr(&road(5, 0.7)) - 0.7).abs() < 0.15);
    }

    #[test]
    fn smooth_road_is_flat() {
        let r = Road::smooth();
        assert!(r.is_smooth());
        assert_eq!(r.velocity(Track::Left, 3.0, 20.0), 0.0);
        assert_eq!(r.height(Track::Right, 3.0), 0.0);
        assert_eq!(r.rms_velocity(20.0), 0.0);
    }

    #[test]
    fn bad_parameters_are_rejected() {
        let base = RandomRoadParams::default();
        let bad = [
            RandomRoadParams {
                n_max: 0.001,
                ..base
            },
            RandomRoadParams {
                correlation: 1.5,
                ..base
            },
            RandomRoadParams {
                components: 0,
                ..base
            },
            RandomRoadParams {
                grid_spacing: 0.1,
                ..base
            },
            RandomRoadParams {
                roughness: Roughness::Gd0(-1.0),
                ..base
            },
            RandomRoadParams {
                waviness: f64::NAN,
                ..base
            },
        ];
        for p in bad {
            assert!(Road::random(&p, 0.0, 10.0).is_err(), "{p:?}");
        }
        assert!(Road::random(&base, 10.0, 0.0).is_err());
    }
}
