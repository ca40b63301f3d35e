//! Building blocks shared by several controllers: the position loop and the
//! attitude-reference stage, Lyapunov and Riccati solvers, the RBF layer and the
//! high-gain observer. None of them is a controller of its own.

pub mod cascade;
pub mod lyapunov;
pub mod observer;
pub mod position_loop;
pub mod rbf;
pub mod riccati;
pub mod robust_adaptive;
pub mod seed001_family;
