//! A vessel seen from own vessel (heading +x, 1 m/s) at every 22.5° of relative bearing,
//! 10 m away and heading back toward own: its zone, own role by the zone, and the named
//! situation.

use petrel_core::Vec2;
use petrel_encounter::encounter::classify;
use petrel_encounter::{PairGeometry, VesselState, Zone};

fn main() {
    let own = VesselState::new(Vec2::zeros(), Vec2::new(1.0, 0.0), 0.0);
    println!("bearing  zone  own role   situation (rules)");
    for k in 0..16 {
        let bearing = f64::from(k) * 22.5;
        // Relative bearings run clockwise from the bow; angles counter-clockwise from +x.
        let angle = -bearing.to_radians();
        let position = Vec2::new(angle.cos(), angle.sin()) * 10.0;
        let heading = angle + std::f64::consts::PI;
        let other = VesselState::new(position, Vec2::new(heading.cos(), heading.sin()), heading);
        let g = PairGeometry::new(&own, &other, 1.0);
        let zone = Zone::of(g.bearing);
        let situation = classify(own.heading, other.heading, &g);
        println!(
            "{bearing:7.1}  {zone:?}     {:<9}  {situation:?} ({})",
            format!("{:?}", zone.role()),
            situation.rules()
        );
    }
}
