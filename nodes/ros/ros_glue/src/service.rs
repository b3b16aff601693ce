//! A service served into a channel: for handlers that live in a node's own loop (so they see
//! its state without locks) or that need `spawn_blocking`, instead of a callback.

use std::sync::Arc;

use cpg_rbf_msgs::RosService;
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
                        if let Err(e) = server.async_send_response(id, response).await {
                            log::warn!("{absolute}: cannot send the reply: {e:?}");
                        }
                    });
                }
                Err(e) => log::warn!("{absolute}: bad request: {e:?}"),
            }
        }
    });
    node.attach_task(task);
    Ok(rx)
}
