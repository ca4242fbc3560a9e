//! Static friction from inclined-plate slide angles: μ = tan(mean α) (the paper's Eq. 1).

use serde::Serialize;

use super::DoeError;

/// Mean and spread of replicate values.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spread {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (n − 1).
    pub std: f64,
    /// Population standard deviation (n), which the paper reports.
    pub std_population: f64,
}

/// Mean, sample and population standard deviation; at least one value.
pub fn spread(values: &[f64]) -> Result<Spread, DoeError> {
    if values.is_empty() || values.iter().any(|v| !v.is_finite()) {
        return Err(DoeError::BadInput(
            "at least one finite value is needed".into(),
        ));
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let ss: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
    Ok(Spread {
        mean,
        std: if values.len() > 1 {
            (ss / (n - 1.0)).sqrt()
        } else {
            0.0
        },
        std_population: (ss / n).sqrt(),
    })
}

/// The `repose friction` result.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrictionResult {
    /// The slide angles, degrees.
    pub angles_deg: Vec<f64>,
    /// Mean slide angle, degrees.
    pub mean_angle_deg: f64,
    /// Sample standard deviation, degrees.
    pub std_angle_deg: f64,
    /// Population standard deviation, degrees.
    pub std_angle_deg_population: f64,
    /// μ = tan(mean angle).
    pub mu: f64,
}

/// μ from slide angles in degrees (each in (0°, 90°)).
pub fn friction_from_angles(angles_deg: &[f64]) -> Result<FrictionResult, DoeError> {
    if let Some(a) = angles_deg
        .iter()
        .find(|a| !(a.is_finite() && **a > 0.0 && **a < 90.0))
    {
        return Err(DoeError::BadInput(format!(
            "slide angle {a}° is out of range (allowed: 0 < angle < 90 degrees)"
        )));
    }
    let s = spread(angles_deg)?;
    Ok(FrictionResult {
        angles_deg: angles_deg.to_vec(),
        mean_angle_deg: s.mean,
        std_angle_deg: s.std,
        std_angle_deg_population: s.std_population,
        mu: s.mean.to_radians().tan(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's section 2.1: 27.5, 28.5, 28° → 0.53; 21, 21, 20.5° → 20.83° → 0.38.
    #[test]
    fn paper_static_friction() {
        let cc = friction_from_angles(&[27.5, 28.5, 28.0]).unwrap();
        assert!((cc.mean_angle_deg - 28.0).abs() < 1e-12);
        assert_eq!((cc.mu * 100.0).round() / 100.0, 0.53);
        let cs = friction_from_angles(&[21.0, 21.0, 20.5]).unwrap();
        assert!((cs.mean_angle_deg - 20.8333).abs() < 1e-4);
        assert_eq!((cs.mu * 100.0).round() / 100.0, 0.38);
    }

    /// The paper's section 3 quotes population SDs: 31.72, 33.26, 29.37 → ±1.6; 31.22, 30.77, 30.31 → ±0.37.
    #[test]
    fn paper_validation_spreads_are_population_sds() {
        let real = spread(&[31.72, 33.26, 29.37]).unwrap();
        assert_eq!((real.std_population * 10.0).round() / 10.0, 1.6);
        assert!((real.std - 1.959).abs() < 1e-3);
        let sim = spread(&[31.22, 30.77, 30.31]).unwrap();
        assert_eq!((sim.std_population * 100.0).round() / 100.0, 0.37);
        assert!(friction_from_angles(&[95.0]).is_err());
    }
}
