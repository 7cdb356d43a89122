//! The SE(3) baseline's integral option (`controller.position.ki`, ours; docs/model.md
//! §10.4) against the closed forms of a constant disturbance.

use skyform::scenario::Scenario;
use skyform::sim::World;

/// px4-quadx hovering at (0, 0, 2) m under SE(3), with a constant disturbance of d along
/// x (m/s²); `extra` is appended to `[controller.position]`. Returns x at the end of 30 s.
fn final_x(d: f64, extra: &str) -> f64 {
    let body = format!(
        "[simulation]\nduration = 30.0\n[reference]\nkind = \"hover\"\nposition = [0.0, 0.0, 2.0]\n\
         [vehicle]\npreset = \"px4-quadx\"\n[collisions]\nenabled = false\n\
         [[disturbance]]\nkind = \"constant\"\naxis = \"x\"\nvalue = {d:?}\n\
         [controller.attitude]\nkind = \"se3\"\n[controller.position]\nkind = \"se3\"\n{extra}"
    );
    let s = Scenario::from_toml(&body).unwrap_or_else(|e| panic!("{e}\n{body}"));
    let f = &s.variants[0].file;
    let mut w = World::new(f.world_setup());
    for _ in 0..f.steps() {
        w.evaluate().unwrap_or_else(|e| panic!("{e:?}"));
        w.advance();
    }
    w.kinematics(0).position.x
}

/// At rest, the x loop balances the disturbance: 0 = −K_p e − K_i I + d. Without the
/// integral the steady error is e = d/K_p (0.5/6.5 = 76.9 mm); with it, e → 0 (İ = e);
/// with the integral term clamped at `i_limit` < d, e = (d − i_limit)/K_p (0.2/6.5 =
/// 30.8 mm). The rotor lag and the attitude loop do not change a steady state.
#[test]
fn the_integral_removes_a_constant_offset_and_its_limit_leaves_the_closed_form_rest() {
    let d = 0.5;
    let kp = 6.5;
    let e = final_x(d, "");
    assert!(
        (e - d / kp).abs() < 1e-4,
        "without ki: {e} m, closed form {}",
        d / kp
    );
    let e = final_x(d, "ki = [2.0, 2.0, 2.0]\n");
    assert!(e.abs() < 1e-3, "with ki: {e} m");
    let e = final_x(d, "ki = [2.0, 2.0, 2.0]\ni_limit = 0.3\n");
    let rest = (d - 0.3) / kp;
    assert!(
        (e - rest).abs() < 1e-4,
        "clamped: {e} m, closed form {rest}"
    );
    // the default (ki = 0) writes no new keys into a scenario copy
    let s = Scenario::from_toml("[controller.position]\nkind = \"se3\"\n").unwrap();
    let text = toml::to_string(&s.variants[0].file.controller.position).unwrap();
    assert!(
        !text.contains("ki =") && !text.contains("i_limit"),
        "{text}"
    );
}
