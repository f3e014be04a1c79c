//! Weight averaging (Polyak & Juditsky 1992; stochastic weight averaging, Izmailov et al. 2018):
//! a network whose every parameter is the mean of the same parameter over `n` networks.
//!
//! # The maths
//! For snapshots `w₁ … wₙ` of one training run, `w̄ = (1/n) Σₖ wₖ`, parameter by parameter
//! (summed in `f64`). At a constant learning rate SGD and Adam do not settle at a minimum but
//! wander around it, each snapshot off to one side; their mean lies nearer the centre of the
//! basin, where the loss is lower and flatter than at any one snapshot. The snapshots must come
//! from one run (or one starting point): the mean of two independently trained networks is no
//! network at all, since their channels are in no common order. The depth network has no
//! batch normalisation, so there are no running statistics to recompute after averaging.
//!
//! ```
//! use burn::tensor::{Device, Tensor};
//! use cylstereo::depth::{DispNetConfig, average};
//! let device = Device::flex();
//! let net = DispNetConfig::new(0.05).init(&device);
//! // The mean of a network with itself is the same network.
//! let mean = average(&[net.clone(), net.clone()]).unwrap();
//! let image = Tensor::<4>::ones([1, 3, 4, 128], &device) * 0.5;
//! let (a, b) = (net.forward(image.clone()), mean.forward(image));
//! let gap: f32 = (a.finest().clone() - b.finest().clone()).abs().max().into_scalar();
//! assert!(gap < 1e-6);
//! ```

use super::model::{DispNet, weight_values};
use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::tensor::{Device, Tensor, TensorData};

/// Why networks cannot be averaged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AverageError {
    /// No network was given.
    #[error("no network to average")]
    Empty,
    /// A network's parameters differ in number or shape from the first's.
    #[error("network {index} has another architecture than the first: {detail}")]
    Mismatch {
        /// Position of the network in the list (0-based).
        index: usize,
        /// The first difference found.
        detail: String,
    },
}

/// The mean of `nets`, parameter by parameter (the module docs): every network must have the
/// first's parameters in number and shape (the same [`super::DispNetConfig`]); the result has
/// the first's configuration.
pub fn average(nets: &[DispNet]) -> Result<DispNet, AverageError> {
    let (first, rest) = nets.split_first().ok_or(AverageError::Empty)?;
    let mut sums = Params::of(first);
    for (i, net) in rest.iter().enumerate() {
        let params = Params::of(net);
        let mismatch = |detail: String| AverageError::Mismatch { index: i + 1, detail };
        if params.0.len() != sums.0.len() {
            return Err(mismatch(format!("{} parameter tensors, the first has {}", params.0.len(), sums.0.len())));
        }
        for (k, ((shape, sum), (other, values))) in sums.0.iter_mut().zip(params.0).enumerate() {
            if *shape != other {
                return Err(mismatch(format!("parameter {k} has shape {other:?}, the first's {shape:?}")));
            }
            sum.iter_mut().zip(values).for_each(|(s, v)| *s += v);
        }
    }
    let n = nets.len() as f64;
    let means =
        sums.0.into_iter().map(|(shape, sum)| TensorData::new(sum.iter().map(|s| (s / n) as f32).collect(), shape));
    let device = first.devices().into_iter().next().unwrap_or_else(Device::flex);
    Ok(first.clone().map(&mut Replace { values: means, device }))
}

/// Every float parameter of a network in visiting order: its shape and values (in `f64`).
struct Params(Vec<(Vec<usize>, Vec<f64>)>);

impl Params {
    fn of(net: &DispNet) -> Self {
        let mut params = Self(Vec::new());
        net.visit(&mut params);
        params
    }
}

impl ModuleVisitor for Params {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let t = param.val();
        let shape = t.dims().to_vec();
        self.0.push((shape, weight_values(t).into_iter().map(f64::from).collect()));
    }
}

/// Replaces a network's float parameters, in visiting order, by `values`.
struct Replace<I> {
    values: I,
    device: Device,
}

impl<I: Iterator<Item = TensorData>> ModuleMapper for Replace<I> {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let data = self.values.next().expect("one value per parameter, counted by the same visit");
        let device = self.device.clone();
        param.map(|_| Tensor::from_data(data, &device))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::depth::DispNetConfig;

    fn params(net: &DispNet) -> Vec<Vec<f64>> {
        Params::of(net).0.into_iter().map(|(_, v)| v).collect()
    }

    #[test]
    fn the_mean_of_two_networks_is_their_parameters_mean() {
        let device = Device::flex();
        device.seed(1);
        let a = DispNetConfig::new(0.05).init(&device);
        device.seed(2);
        let b = DispNetConfig::new(0.05).init(&device);
        let mean = average(&[a.clone(), b.clone()]).unwrap();
        let (pa, pb, pm) = (params(&a), params(&b), params(&mean));
        assert_eq!(pm.len(), pa.len());
        let mut differ = 0;
        for ((x, y), m) in pa.iter().zip(&pb).zip(&pm) {
            for ((x, y), m) in x.iter().zip(y).zip(m) {
                assert!((m - 0.5 * (x + y)).abs() < 1e-6, "{m} is not the mean of {x} and {y}");
                differ += usize::from(x != y);
            }
        }
        assert!(differ > 1000, "the two initialisations should differ ({differ} values do)");
    }

    #[test]
    fn one_network_is_its_own_mean() {
        let net = DispNetConfig::new(0.05).init(&Device::flex());
        assert_eq!(params(&average(std::slice::from_ref(&net)).unwrap()), params(&net));
    }

    #[test]
    fn no_network_and_another_width_are_refused() {
        let device = Device::flex();
        assert_eq!(average(&[]).unwrap_err(), AverageError::Empty);
        let (narrow, wide) = (DispNetConfig::new(0.05).init(&device), DispNetConfig::new(0.1).init(&device));
        match average(&[narrow.clone(), narrow, wide]) {
            Err(AverageError::Mismatch { index: 2, detail }) => assert!(detail.contains("shape"), "{detail}"),
            other => panic!("{:?}", other.map(|_| ())),
        }
    }
}
