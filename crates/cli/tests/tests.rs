//! `teachbots` command-line tests, one binary (ripgrep's layout).

// `teachbots emulate` on the simulated world and `teachbots robot` talking to it over its pty.
mod robot_link;
