//! CartPole against trajectories generated with Gymnasium (fixtures/gen_cartpole_fixture.py).
use morph::Morphology;
use tasks::{Env, Reset, TaskModel, TaskOptions};

#[test]
fn dynamics_match_gymnasium() {
    let text = include_str!("fixtures/cartpole.json");
    let fixture: serde_json::Value = serde_json::from_str(text).unwrap();
    let cases = fixture["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 5);
    let mut max_err = 0.0f64;
    for case in cases {
        let m = Morphology::new(
            case["masspole"].as_f64().unwrap(),
            case["length"].as_f64().unwrap(),
        );
        let model = TaskModel::build(registry::CARTPOLE, m, &TaskOptions::default()).unwrap();
        let mut env = model.make_env().unwrap();
        let mut obs = [0.0; 4];
        env.reset(Reset::Reference, &mut obs).unwrap();
        let actions = case["actions"].as_array().unwrap();
        let states = case["states"].as_array().unwrap();
        for (t, a) in actions.iter().enumerate() {
            // Gym's action 1 pushes right; our single network output pushes right when > 0.
            let act = if a.as_i64().unwrap() == 1 { 0.7 } else { -0.7 };
            let step = env.step(&[act], &mut obs).unwrap();
            let want: Vec<f64> = states[t]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let want_obs: Vec<f64> = case["obs"][t]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let TaskEnvState(state) = TaskEnvState::of(&env);
            for k in 0..4 {
                max_err = max_err.max((state[k] - want[k]).abs());
                assert_eq!(obs[k], want_obs[k], "obs {k} at step {t} of {m}");
            }
            assert_eq!(
                step.terminated,
                case["terminated"][t].as_bool().unwrap(),
                "step {t} of {m}"
            );
            assert_eq!(step.reward, 1.0);
        }
    }
    // Same formulas in the same order: the trajectories agree bit for bit.
    assert_eq!(max_err, 0.0, "max state error {max_err}");
}

struct TaskEnvState([f64; 4]);

impl TaskEnvState {
    fn of(env: &tasks::TaskEnv) -> Self {
        let e = env
            .downcast_ref::<tasks::cartpole::CartPoleEnv>()
            .expect("a CartPole env");
        TaskEnvState(e.state())
    }
}
