//! Cooperative scheduling on the server's runtime.

use std::task::Poll;

/// Give way to the tasks already woken, and go on once they have run.
///
/// [`tokio::task::yield_now`] waits for the runtime's next look at its
/// sockets and timers, and wakes the tasks that yielded in reverse order;
/// this only queues the task behind those already woken, so that two tasks
/// that give way in turn run in the order they did.
pub(crate) async fn after_woken_tasks() {
    let mut queued = false;
    std::future::poll_fn(|cx| {
        if queued {
            return Poll::Ready(());
        }
        queued = true;
        cx.waker().wake_by_ref();
        Poll::Pending
    })
    .await
}
