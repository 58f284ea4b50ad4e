//! The iterative Bayesian filter: quasi-random designs, likelihoods, posterior weights, Gaussian-mixture resampling. Pure maths, no I/O.
