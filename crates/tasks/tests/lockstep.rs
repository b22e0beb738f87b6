//! Episodes stepped in lockstep ([`tasks::Lockstep`]) end exactly as when run one at a time
//! ([`tasks::run_episode`]): the same reward to the bit, the same steps, the same end, on
//! every task, whatever the width and whichever episodes share a batch; a job that cannot run
//! is handed back with its error and the others go on.

use morph::Morphology;
use registry::Task;
use tasks::{
    run_episode, Episode, LaneJob, LaneJobs, Lockstep, Mlp, NetworkVariant, Reset, Scratch,
};
use tasks::{TaskEnv, TaskModel, TaskOptions};

fn model(task: Task) -> TaskModel {
    let [p1, p2] = task.info().default_body();
    TaskModel::build(task, Morphology::new(p1, p2), &TaskOptions::default()).expect("model")
}

/// Jobs from a list, environments made on demand and reused, results by job.
struct List<'a> {
    model: &'a TaskModel,
    jobs: std::iter::Enumerate<std::slice::Iter<'a, (Vec<f64>, Reset)>>,
    envs: Vec<TaskEnv>,
    made: usize,
    results: Vec<Option<Result<Episode, tasks::Error>>>,
}

impl<'a> List<'a> {
    fn run(
        model: &'a TaskModel,
        jobs: &'a [(Vec<f64>, Reset)],
        lockstep: &mut Lockstep<TaskEnv>,
    ) -> Self {
        let mut list = List {
            model,
            jobs: jobs.iter().enumerate(),
            envs: Vec::new(),
            made: 0,
            results: (0..jobs.len()).map(|_| None).collect(),
        };
        lockstep.run(&mut list);
        list
    }
}

impl<'a> LaneJobs<'a, TaskEnv> for List<'a> {
    fn next(&mut self) -> Option<LaneJob<'a, TaskEnv>> {
        let (id, (params, reset)) = self.jobs.next()?;
        let env = self.envs.pop().unwrap_or_else(|| {
            self.made += 1;
            self.model.make_env().expect("env")
        });
        Some(LaneJob {
            id,
            env,
            params,
            reset: *reset,
        })
    }
    fn done(&mut self, id: usize, env: TaskEnv, result: Result<Episode, tasks::Error>) {
        self.envs.push(env);
        self.results[id] = Some(result);
    }
}

fn key(ep: &Episode) -> (u64, usize, bool, bool) {
    (ep.reward.to_bits(), ep.steps, ep.terminated, ep.unstable)
}

#[test]
fn lockstep_episodes_equal_one_at_a_time_on_every_task() {
    for task in Task::all() {
        let model = model(task);
        let max_steps = if task == registry::CARTPOLE { 1001 } else { 80 };
        for variant in [NetworkVariant::Reference, NetworkVariant::Paper] {
            let mlp = Mlp::new(task.info().network, variant);
            // Controllers of very different episode lengths: small weights balance or stand
            // for a while, large ones fall at once.
            let jobs: Vec<(Vec<f64>, Reset)> = (0..11)
                .map(|k| {
                    let half = [0.05, 0.5, 3.0][k % 3];
                    let reset = if k % 2 == 0 {
                        Reset::Reference
                    } else {
                        Reset::Seeded(1000 + k as u64)
                    };
                    (mlp.random_params(k as u64, half), reset)
                })
                .collect();
            let mut scratch = Scratch::new(&mlp);
            let mut env = model.make_env().expect("env");
            let want: Vec<_> = jobs
                .iter()
                .map(|(p, r)| {
                    let ep = run_episode(&mut env, &mlp, p, *r, max_steps, &mut scratch, None);
                    key(&ep.expect("episode"))
                })
                .collect();
            for width in [1, 3, 8, 16] {
                let mut lockstep: Lockstep<TaskEnv> = Lockstep::new(mlp, width, max_steps);
                let list = List::run(&model, &jobs, &mut lockstep);
                assert!(list.made <= width, "{task}: one env a lane at most");
                let got: Vec<_> = list
                    .results
                    .into_iter()
                    .map(|g| key(&g.expect("every job ran").expect("episode")))
                    .collect();
                assert_eq!(got, want, "{task} {variant} width {width}");
            }
        }
    }
}

#[test]
fn a_job_that_cannot_run_is_handed_back_with_its_error_and_the_rest_run() {
    let model = model(registry::CARTPOLE);
    let mlp = Mlp::new(registry::CARTPOLE.info().network, NetworkVariant::Reference);
    let good = mlp.random_params(3, 0.5);
    let jobs = [
        (good.clone(), Reset::Reference),
        (vec![0.0; 7], Reset::Reference),
        (good, Reset::Reference),
    ];
    let mut lockstep: Lockstep<TaskEnv> = Lockstep::new(mlp, 2, 200);
    let list = List::run(&model, &jobs, &mut lockstep);
    let [a, b, c]: [_; 3] = list
        .results
        .into_iter()
        .map(|r| r.expect("handed back"))
        .collect::<Vec<_>>()
        .try_into()
        .expect("three");
    let msg = b.expect_err("7 weights do not fit").to_string();
    assert!(msg.contains("121") && msg.contains('7'), "{msg}");
    assert_eq!(key(&a.expect("runs")), key(&c.expect("runs")));
}

#[test]
fn a_network_of_another_shape_and_a_zero_step_limit_hand_every_job_back() {
    let model = model(registry::CARTPOLE);
    // 3 inputs, 24 hidden, 1 output: 121 weights, as CartPole's network, so the weights are
    // taken and the input size is refused after them; the lane must be given back.
    let odd = Mlp::new([3, 24, 1], NetworkVariant::Reference);
    assert_eq!(odd.n_params(), 121);
    let jobs: Vec<_> = (0..5)
        .map(|k| (odd.random_params(k, 0.5), Reset::Reference))
        .collect();
    let mut lockstep: Lockstep<TaskEnv> = Lockstep::new(odd, 2, 200);
    let list = List::run(&model, &jobs, &mut lockstep);
    for r in list.results {
        let msg = r.expect("handed back").expect_err("3 inputs").to_string();
        assert!(msg.contains("input layer"), "{msg}");
    }
    let mlp = Mlp::new(registry::CARTPOLE.info().network, NetworkVariant::Reference);
    let jobs: Vec<_> = (0..5)
        .map(|k| (mlp.random_params(k, 0.5), Reset::Reference))
        .collect();
    let mut lockstep: Lockstep<TaskEnv> = Lockstep::new(mlp, 2, 0);
    for r in List::run(&model, &jobs, &mut lockstep).results {
        assert_eq!(r.expect("handed back").expect("runs").steps, 0);
    }
}
