//! Experiments of the paper: the arm (Fig. 6) and the punches (Table II, Figs. 7–9).

pub mod results;
