//! A service served into a channel: for handlers that live in a node's own loop (so they see
//! its state without locks) or that need `spawn_blocking`, instead of a callback.

use std::{
    sync::Arc,
    time::{Duration, Instant},
};

use cpg_rbf_msgs::RosService;
use ros2_client::{RmwRequestId, Server};
use tokio::sync::{mpsc, oneshot};

use crate::{Result, RosNode};

/// A call of service `S` handed to the node's loop: answer it with [`ServiceCall::reply`].
#[derive(Debug)]
pub struct ServiceCall<S: RosService> {
    pub request: S::Request,
    caller: ros2_client::Gid,
    reply: oneshot::Sender<S::Response>,
}

impl<S: RosService> ServiceCall<S> {
    /// The calling client (the GID of its request writer): the same for every call of one
    /// client, different between clients (e.g. to serve several callers in turn).
    pub fn caller(&self) -> ros2_client::Gid {
        self.caller
    }

    /// Sends the response back to the caller.
    pub fn reply(self, response: S::Response) {
        // The serving task is gone only when the node stops.
        let _ = self.reply.send(response);
    }
}

/// Serves `S` on `service` (resolved) from a task that forwards each request into the
/// returned channel and sends back what the receiver replies (replies may be sent in any
/// order). For handlers that live in a node's loop or need `spawn_blocking`.
pub fn service_channel<S: RosService>(
    node: &mut RosNode,
    service: &str,
) -> Result<mpsc::Receiver<ServiceCall<S>>> {
    use futures::StreamExt;
    let server = Arc::new(node.server::<S>(service)?);
    let absolute = node.resolve(service)?;
    let (tx, rx) = mpsc::channel::<ServiceCall<S>>(16);
    let task = tokio::spawn(async move {
        let requests = server.receive_request_stream();
        futures::pin_mut!(requests);
        while let Some(request) = requests.next().await {
            match request {
                Ok((id, request)) => {
                    let (reply_tx, reply_rx) = oneshot::channel();
                    if tx
                        .send(ServiceCall {
                            request,
                            caller: id.writer_gid,
                            reply: reply_tx,
                        })
                        .await
                        .is_err()
                    {
                        break;
                    }
                    // Each reply on its own task: a slow handler (an episode) does not hold
                    // up the next request.
                    let server = Arc::clone(&server);
                    let absolute = absolute.clone();
                    tokio::spawn(async move {
                        let Ok(response) = reply_rx.await else { return };
                        send_reply(&server, id, response, &absolute).await;
                    });
                }
                Err(e) => log::warn!("{absolute}: bad request: {e:?}"),
            }
        }
    });
    node.attach_task(task);
    Ok(rx)
}

/// How long a server waits for a caller's reply reader to be matched before it replies
/// anyway (see [`send_reply`]). Discovery between two processes on one host takes a few
/// milliseconds to a few hundred under load.
pub const REPLY_MATCH_WAIT: Duration = Duration::from_secs(2);

/// Sends `response` to the caller of request `id` on `server` (named `what` in logs), once
/// the server's reply writer has matched the caller's reply reader, waiting at most
/// [`REPLY_MATCH_WAIT`].
///
/// Discovery is not symmetric: a client sees the server's request reader and reply writer
/// (`wait_for_service`) and sends, possibly before the server's reply writer has matched the
/// client's reply reader; a reliable volatile writer drops a reply written before that
/// match, and the caller waits forever. rmw_cyclonedds waits in the same way before its
/// replies. Every service server of the suite replies through here; ros2-client's action
/// server (pibb_trainer's `~/train`) replies on its own path and does not wait.
pub async fn send_reply<Req, Resp>(
    server: &Server<Req, Resp>,
    id: RmwRequestId,
    response: Resp,
    what: &str,
) where
    Req: ros2_client::Message + 'static,
    Resp: ros2_client::Message + 'static,
{
    let deadline = Instant::now() + REPLY_MATCH_WAIT;
    while !server.response_reader_matched(&id) {
        if Instant::now() >= deadline {
            log::warn!(
                "{what}: the caller's reply reader is not matched after {REPLY_MATCH_WAIT:?}; \
                 replying anyway (the reply may be lost)"
            );
            break;
        }
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
    if let Err(e) = server.async_send_response(id, response).await {
        log::warn!("{what}: cannot send the reply: {e:?}");
    }
}
