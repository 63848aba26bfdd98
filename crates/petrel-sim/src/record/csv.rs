//! The recording's CSV files: the time series, the events and the COLREGs assessment.

use super::Recording;
use std::io::{self, Write};

impl Recording {
    /// Writes the COLREGs assessment, one row per vessel and encounter.
    ///
    /// # Errors
    /// I/O errors of `w`.
    pub fn write_encounters_csv(&self, w: &mut impl Write) -> io::Result<()> {
        writeln!(
            w,
            "own,other,situation,rules,onset_t_s,onset_range_m,cpa_m,cpa_t_s,\
             min_hull_clearance_m,manoeuvre_t_s,direction,course_change_deg,speed_change,\
             apparent,compliant,score,reasons"
        )?;
        for (i, j, a) in self.assessments() {
            let m = a.manoeuvre.as_ref();
            let or_empty = |v: Option<String>| v.unwrap_or_default();
            writeln!(
                w,
                "{},{},{:?},\"{}\",{},{},{},{},{},{},{},{},{},{},{},{},\"{}\"",
                self.name(i),
                self.name(j),
                a.situation,
                a.verdict.rules,
                a.onset_t,
                a.onset_range,
                a.cpa,
                a.cpa_t,
                or_empty(a.min_clearance.map(|c| c.to_string())),
                or_empty(m.map(|m| m.t.to_string())),
                or_empty(m.map(|m| m.direction.name().to_string())),
                or_empty(m.map(|m| m.course_change_deg.to_string())),
                or_empty(m.map(|m| m.speed_change.to_string())),
                or_empty(m.map(|m| m.apparent.to_string())),
                a.verdict.compliant,
                a.score,
                a.verdict.reasons.join("; ")
            )?;
        }
        Ok(())
    }

    /// The CSV header: every column with its unit.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec![
            "t_s".to_string(),
            "leader_x_m".into(),
            "leader_y_m".into(),
            "leader_vx_m_s".into(),
            "leader_vy_m_s".into(),
        ];
        for (i, n) in self.names.iter().enumerate() {
            let mut col = |s: &str| h.push(format!("{n}_{s}"));
            for s in ["x_m", "y_m", "vx_m_s", "vy_m_s", "heading_rad"] {
                col(s);
            }
            if self.is_uav[i] {
                for s in ["z_m", "vz_m_s", "z_ref_m"] {
                    col(s);
                }
            } else {
                for s in ["surge_m_s", "sway_m_s", "yaw_rate_rad_s"] {
                    col(s);
                }
            }
            for s in [
                "ex_m", "ey_m", "evx_m_s", "evy_m_s", "e1x_m", "e1y_m", "e2x_m_s", "e2y_m_s",
            ] {
                col(s);
            }
            if self.is_uav[i] {
                for s in [
                    "ux_n",
                    "uy_n",
                    "uz_n",
                    "ux_applied_n",
                    "uy_applied_n",
                    "uz_applied_n",
                ] {
                    col(s);
                }
            } else {
                for s in ["tau_u_n", "tau_r_nm", "tau_u_applied_n", "tau_r_applied_nm"] {
                    col(s);
                }
            }
            for s in [
                "fhat_x_m_s2",
                "fhat_y_m_s2",
                "f_x_m_s2",
                "f_y_m_s2",
                "aca_x_m_s2",
                "aca_y_m_s2",
            ] {
                col(s);
            }
        }
        for name in &self.traffic_names {
            for s in ["x_m", "y_m", "vx_m_s", "vy_m_s", "heading_rad"] {
                h.push(format!("{name}_{s}"));
            }
        }
        for &(i, j) in &self.pairs {
            h.push(format!("d_{}_{}_m", self.name(i), self.name(j)));
        }

        for &(i, j) in &self.pairs {
            h.push(format!(
                "hull_clearance_{}_{}_m",
                self.name(i),
                self.name(j)
            ));
        }
        if !self.obstacles.is_empty() {
            for &i in &self.usvs {
                h.push(format!("obstacle_clearance_{}_m", self.names[i]));
            }
        }
        h
    }

    /// Writes the time series as CSV: the header, then one row per control sample.
    /// Numbers use Rust's shortest round-trip formatting, so output is reproducible bit for bit.
    ///
    /// # Errors
    /// I/O errors of `w`.
    pub fn write_csv(&self, w: &mut impl Write) -> io::Result<()> {
        writeln!(w, "{}", self.header().join(","))?;
        let mut row: Vec<f64> = Vec::new();
        for k in 0..self.len() {
            row.clear();
            self.row(k, &mut row);
            let mut first = true;
            for v in &row {
                if !first {
                    w.write_all(b",")?;
                }
                first = false;
                write!(w, "{v}")?;
            }
            w.write_all(b"\n")?;
        }
        Ok(())
    }

    /// The time series as one row-major table: [`Self::len`] rows of the [`Self::header`]'s
    /// columns, the numbers of `timeseries.csv`.
    pub fn table(&self) -> Vec<f64> {
        let mut table = Vec::with_capacity(self.len() * self.header().len());
        for k in 0..self.len() {
            self.row(k, &mut table);
        }
        table
    }

    /// Appends sample `k`'s row of the time series to `row`, in the [`Self::header`]'s order.
    pub fn row(&self, k: usize, row: &mut Vec<f64>) {
        let l = &self.leader[k];
        row.extend([
            self.times[k],
            l.position.x,
            l.position.y,
            l.velocity.x,
            l.velocity.y,
        ]);
        for i in 0..self.names.len() {
            let a = self.agent(k, i);
            let c = &a.command;
            row.extend([
                a.position.x,
                a.position.y,
                a.velocity.x,
                a.velocity.y,
                a.heading,
            ]);
            if self.is_uav[i] {
                row.extend([a.z, a.vz, a.z_ref]);
            } else {
                row.extend(a.body_velocity.iter().copied());
            }
            row.extend([
                a.error.x,
                a.error.y,
                a.velocity_error.x,
                a.velocity_error.y,
                c.e1.x,
                c.e1.y,
                c.e2.x,
                c.e2.y,
            ]);
            row.extend([c.input.x, c.input.y]);
            if self.is_uav[i] {
                row.push(c.vertical);
            }
            row.extend([a.applied.x, a.applied.y]);
            if self.is_uav[i] {
                row.push(a.applied_vertical);
            }
            row.extend([
                c.lumped_estimate.x,
                c.lumped_estimate.y,
                a.lumped.x,
                a.lumped.y,
                c.avoidance.x,
                c.avoidance.y,
            ]);
        }
        for s in 0..self.traffic_names.len() {
            let ship = self.traffic_at(k, s);
            row.extend([
                ship.position.x,
                ship.position.y,
                ship.velocity.x,
                ship.velocity.y,
                ship.heading,
            ]);
        }
        let p = self.pairs.len();
        row.extend_from_slice(&self.distances[k * p..(k + 1) * p]);
        row.extend_from_slice(&self.clearances[k * p..(k + 1) * p]);
        if !self.obstacles.is_empty() {
            let u = self.usvs.len();
            row.extend_from_slice(&self.obstacle_clearances[k * u..(k + 1) * u]);
        }
    }

    /// Writes the encounter events as CSV.
    ///
    /// # Errors
    /// I/O errors of `w`.
    pub fn write_events_csv(&self, w: &mut impl Write) -> io::Result<()> {
        writeln!(
            w,
            "t_s,event,own,other,range_m,hull_clearance_m,zone,ring,role,situation,colregs_rules,value"
        )?;
        // Empty for a number an event does not have.
        let finite = |x: f64| {
            if x.is_finite() {
                x.to_string()
            } else {
                String::new()
            }
        };
        for e in &self.events {
            if e.range.is_nan() {
                // An event of one agent alone (an assumption's): no pair, no geometry.
                writeln!(
                    w,
                    "{},{},{},{},,,,,,,,{}",
                    e.t,
                    e.kind.name(),
                    self.name(e.own),
                    self.name(e.other),
                    finite(e.value)
                )?;
                continue;
            }
            writeln!(
                w,
                "{},{},{},{},{},{},{:?},{:?},{:?},{:?},\"{}\",{}",
                e.t,
                e.kind.name(),
                self.name(e.own),
                self.name(e.other),
                e.range,
                // None for an event that is not about hulls (a link's).
                finite(e.clearance),
                e.zone,
                e.ring,
                e.role,
                e.situation,
                e.situation.rules(),
                finite(e.value)
            )?;
        }
        Ok(())
    }
}
