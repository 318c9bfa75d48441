//! The planning core: no I/O, no ROS, no clock. Randomness comes in as `&mut impl Rng`,
//! cancellation and progress through [`episodes::Monitor`].

pub mod actions;
pub mod astar;
pub mod band;
pub mod cell;
pub mod costmap;
pub mod deferred;
pub mod env;
pub mod episodes;
pub mod escape;
pub mod goal_values;
pub mod grid;
pub mod kept;
pub mod learners;
pub mod maps;
pub mod move_penalties;
pub mod moves;
pub mod params;
pub mod path;
pub mod planner;
pub mod prior;
pub mod qtable;
pub mod reference;
pub mod relax;
pub mod repair;
pub mod settled;
pub mod smooth;
pub mod transfer;
pub mod validity;
pub mod value_cache;
