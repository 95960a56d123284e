//! Why a goal client must stay until plannerd has taken its goal (docs/ipc.md §2.1):
//! iceoryx2 drops a sample whose publisher left before the subscriber connected to
//! it, but keeps one the subscriber had connected to before the publisher left.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use ipc_types::transport::{
    create_node, goal_request, unique_prefix, GoalPublisher, GoalSubscriber, IpcCleanup,
};

#[test]
fn a_goal_sent_by_a_publisher_that_left_before_the_subscriber_connected_is_lost() {
    let prefix = unique_prefix("goal_gone");
    let _ipc = IpcCleanup::new(&prefix);
    let sub_node = create_node("t_planner", Some(&prefix)).unwrap();
    let goals = GoalSubscriber::create(&sub_node).unwrap();
    {
        let node = create_node("t_client", Some(&prefix)).unwrap();
        let mut p = GoalPublisher::create(&node).unwrap();
        assert_eq!(p.subscriber_count(), 1);
        p.send(goal_request(7, (1.0, 2.0, 0.0), (9.0, 2.0)))
            .unwrap();
        // The client leaves before the subscriber looked.
    }
    let got = goals.take_all().unwrap();
    assert!(
        got.is_empty(),
        "iceoryx2 now keeps it: {got:?} (docs/ipc.md §2.1 may relax)"
    );
}

#[test]
fn a_goal_is_kept_when_the_subscriber_connected_before_the_publisher_left() {
    let prefix = unique_prefix("goal_kept");
    let _ipc = IpcCleanup::new(&prefix);
    let sub_node = create_node("t_planner", Some(&prefix)).unwrap();
    let goals = GoalSubscriber::create(&sub_node).unwrap();
    {
        let node = create_node("t_client", Some(&prefix)).unwrap();
        let mut p = GoalPublisher::create(&node).unwrap();
        // The subscriber connects (any receive does) while the publisher lives.
        assert!(goals.take_all().unwrap().is_empty());
        p.send(goal_request(7, (1.0, 2.0, 0.0), (9.0, 2.0)))
            .unwrap();
    }
    let got = goals.take_all().unwrap();
    assert_eq!(got.len(), 1, "{got:?}");
    assert_eq!(got[0].goal_id, 7);
}
