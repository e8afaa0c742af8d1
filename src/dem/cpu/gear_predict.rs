//! CPU twin of `gear_predict` in `shaders/dem/gear.wgsl`: Gear predictor for every grain.

use crate::dem::gear;
use crate::dem::state::Grains;

/// `gear_predict`: Pascal-triangle Taylor step of positions and angular velocities.
pub fn gear_predict(grains: &mut Grains) {
    super::for_each_grain(&mut grains.x, &mut grains.w, |_, x, w| {
        gear::predict(x);
        gear::predict(w);
    });
}
