//! The command-line tool's integration tests, one module a topic, linked into one test
//! binary (a binary per file would link the library once each).

mod cli_bad_inputs;
mod cli_dmp_params;
mod cli_end_to_end;
mod cli_improve;
mod cli_joint_trajectory;
mod cli_limits;
mod cli_obstacles;
mod cli_register;
mod cli_task_values;
mod cli_view;
mod common;
mod report_atomic;
mod report_render;
mod reproduce_quick;
mod viewer_chromium;
mod viewer_html;
