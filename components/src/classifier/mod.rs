//! Classifiers: components that decide a discrete intention from signals (`classifier.grasp`).

pub mod grasp;
