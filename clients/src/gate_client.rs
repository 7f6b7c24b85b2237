//! A client of `glance-gated`: send a grasp hypothesis, wait for the verdict.

use std::time::{Duration, Instant};

use glance_ipc::{GraspQuery, GraspVerdict, Header, Validate, qos};
use iceoryx2::pending_response::PendingResponse;
use iceoryx2::port::client::Client;
use iceoryx2::prelude::ipc;

use crate::{AttachError, Glance};

/// Silence after which an unanswered query is sent again.
const RESEND: Duration = Duration::from_millis(250);

type PendingVerdict = PendingResponse<ipc::Service, GraspQuery, (), GraspVerdict, ()>;

/// A request–response client of the task gate (`<prefix>/gate/grasp`).
pub struct GateClient {
    client: Client<ipc::Service, GraspQuery, (), GraspVerdict, ()>,
    service: String,
    seq: u64,
}

/// Why a query got no verdict.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GateQueryError {
    /// Sending failed (e.g. too many unanswered queries in flight).
    #[error("sending to {service}: {message}")]
    Send {
        /// The service.
        service: String,
        /// The iceoryx2 error.
        message: String,
    },
    /// No answer within the timeout (is `glance-gated` running with this prefix?).
    #[error("no answer from {service} within {timeout:?} (is glance-gated running?)")]
    Timeout {
        /// The service.
        service: String,
        /// The timeout.
        timeout: Duration,
    },
    /// The answer failed validation (a buggy or hostile server): never passed on.
    #[error("invalid verdict from {service}: {error}")]
    Invalid {
        /// The service.
        service: String,
        /// What was wrong.
        error: glance_ipc::InvalidSample,
    },
    /// Receiving failed.
    #[error("receiving from {service}: {message}")]
    Receive {
        /// The service.
        service: String,
        /// The iceoryx2 error.
        message: String,
    },
}

impl GateClient {
    /// Opens the gate service of `glance`.
    pub fn open(glance: &Glance) -> Result<Self, AttachError> {
        let name = glance.names().gate();
        let service = name.to_string();
        let err = |e: String| AttachError::Service {
            service: service.clone(),
            message: e,
        };
        let client = qos::open_request_response::<ipc::Service, GraspQuery, GraspVerdict>(
            glance.node(),
            &name,
        )
        .map_err(|e| err(format!("{e:?}")))?
        .client_builder()
        .create()
        .map_err(|e| err(format!("{e:?}")))?;
        Ok(Self {
            client,
            service,
            seq: 0,
        })
    }

    /// Sends `query` (header filled in here) and waits up to `timeout` for the verdict.
    /// Polls every 50 µs: a gate answer takes tens of microseconds.
    pub fn ask(
        &mut self,
        mut query: GraspQuery,
        timeout: Duration,
    ) -> Result<GraspVerdict, GateQueryError> {
        let now = glance::rt::monotonic_ns();
        query.header = Header::new(self.seq, now, now);
        self.seq += 1;
        let deadline = Instant::now() + timeout;
        loop {
            let pending = self.send_connected(query, deadline, timeout)?;
            // A request can reach a server that was killed and whose connection iceoryx2 has
            // not cleaned up yet: without an answer within RESEND, send it again (to the
            // restarted server). A gate answers in tens of microseconds.
            let resend_at = Instant::now() + RESEND;
            loop {
                match pending.receive() {
                    Ok(Some(r)) => {
                        let v = *r.payload();
                        return match v.check() {
                            Ok(()) => Ok(v),
                            Err(error) => Err(GateQueryError::Invalid {
                                service: self.service.clone(),
                                error,
                            }),
                        };
                    }
                    Ok(None) => {}
                    Err(e) => {
                        return Err(GateQueryError::Receive {
                            service: self.service.clone(),
                            message: format!("{e:?}"),
                        });
                    }
                }
                let now = Instant::now();
                if now >= deadline {
                    return Err(GateQueryError::Timeout {
                        service: self.service.clone(),
                        timeout,
                    });
                }
                if now >= resend_at {
                    break;
                }
                std::thread::sleep(Duration::from_micros(50));
            }
        }
    }

    /// Sends `query` until a server is connected (a gate that is starting up) or `deadline`.
    fn send_connected(
        &mut self,
        query: GraspQuery,
        deadline: Instant,
        timeout: Duration,
    ) -> Result<PendingVerdict, GateQueryError> {
        loop {
            let pending = self
                .client
                .send_copy(query)
                .map_err(|e| GateQueryError::Send {
                    service: self.service.clone(),
                    message: format!("{e:?}"),
                })?;
            if pending.number_of_server_connections() > 0 {
                return Ok(pending);
            }
            drop(pending);
            if Instant::now() >= deadline {
                return Err(GateQueryError::Timeout {
                    service: self.service.clone(),
                    timeout,
                });
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}
