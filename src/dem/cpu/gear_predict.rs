//! CPU twin of `shaders/dem/gear_predict.wgsl`: Gear predictor for every grain.

use crate::dem::gear;
use crate::dem::state::Grains;
use rayon::prelude::*;

/// `gear_predict`: Pascal-triangle Taylor step of positions and angular velocities.
pub fn gear_predict(grains: &mut Grains) {
    if grains.len() >= super::PARALLEL_MIN {
        grains.x.par_iter_mut().for_each(gear::predict);
        grains.w.par_iter_mut().for_each(gear::predict);
    } else {
        grains.x.iter_mut().for_each(gear::predict);
        grains.w.iter_mut().for_each(gear::predict);
    }
}
