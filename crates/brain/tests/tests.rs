//! Integration tests of teachbots-brain (one binary, as ripgrep does).

// The integer locator against float geometry over the working range.
mod locator;
// Update rules: bounds, no wrap, the excess rule keeps the order (10^6 random updates).
mod learning;
// Roulette-wheel frequencies against (Q+1)/Σ(Q+1), chi-square.
mod roulette;
// Behaviours, arbiter, capture and the RAM budget.
mod behaviour;
