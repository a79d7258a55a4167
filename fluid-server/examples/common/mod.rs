//! The peers' dam break (a 1 x 2 m column in a 4 x 3 m tank, the layout of
//! issue 6's side-by-side), shared by the `fluid_step` and `fluid_scaling`
//! examples.
use cosim_proto::{FluidConfig, Rect};

/// The case at spacing `dp`: the paper's fluid (Gaussian 3h, h = 1.33 dp,
/// c_f = 10 sqrt(g H), alpha = 0.1, CFL 0.25), or Wendland C2 (support 2h);
/// `gather`: each particle over all its neighbours instead of the symmetric sweep.
pub fn dam_break_config(dp: f64, wendland: bool, gather: bool) -> FluidConfig {
    let h = 1.33 * dp;
    let support = if wendland { 2.0 * h } else { 3.0 * h };
    let layers = sph::wall_layers(support, dp);
    let walls = sph::tank_walls([0.0, 0.0], 4.0, 3.0, dp, layers).into_iter().map(|r| Rect { x0: r.x0, y0: r.y0, x1: r.x1, y1: r.y1, ..Default::default() }).collect();
    FluidConfig {
        contract_version: cosim_proto::CONTRACT_VERSION,
        dp,
        h_factor: 1.33,
        rho0: 1000.0,
        gravity_y: -9.8,
        depth: 2.0,
        sound_speed_factor: 10.0,
        alpha: 0.1,
        gamma: 7.0,
        cfl: 0.25,
        kernel: wendland as i32,
        pair_sweep: gather as i32,
        fluid_blocks: vec![Rect { x0: 0.0, y0: 0.0, x1: 1.0, y1: 2.0, ..Default::default() }],
        wall_blocks: walls,
        domain: Some(Rect { x0: -0.2, y0: -0.2, x1: 4.2, y1: 4.0, ..Default::default() }),
        ..Default::default()
    }
}
