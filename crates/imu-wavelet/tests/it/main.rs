//! The transform's behaviour and its agreement with PyWavelets, one test binary (one link) with a module a subject.

mod properties;
mod pywt_reference;
