//! MercuryDPM (placeholder)
