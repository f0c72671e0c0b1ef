//! kuchipaku-viewer
