//! SVG profiles (filled in below).
